// One mpc-motor step at H = 6 (discretisation, condensing, warm-started QP solve) on the inputs of a real run of
// accel-lanechange-decel, and Ipopt on the same QPs in the same run for the ratio. Per-call times are recorded and
// reported as median / p99 / max counters (Google Benchmark's own mean is over its iterations).
// BM_MpcMotorFormulation compares, in the same run, the drive-limit formulation (current polygon and torque rows,
// the default) with seed 000's eq. 17 boxes, on the inputs of accel-lanechange-decel and of the WLTC class 3b's
// saturated stretches (hard accelerations and brakings of vehicle-a).
// BM_MpcTotalAgainstMotor runs mpc-motor and mpc-total (alloc/mpc_total.hpp) in the same run on the same inputs:
// those mpc-total saw in closed loop on accel-lanechange-decel with vehicle-a-inv (inverter losses on), and on the
// WLTC's saturated stretches; the ratio of the two is the cost of the total-loss terms and the friction circle.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <utility>
#include <vector>

#include "alloc/mpc_motor.hpp"
#include "alloc/mpc_total.hpp"
#include "ipopt_reference.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"

namespace {

using ev4wd::AllocationInput;

/// The allocation inputs and QPs of a real closed-loop run (recorded once).
struct Recorded {
  std::vector<AllocationInput> inputs;
  std::vector<ev4wd::qp::Problem> qps;
};

/// The inputs mpc-motor saw in closed-loop runs of the WLTC's saturated stretches.
const std::vector<AllocationInput>& wltc_saturated_inputs() {
  static const std::vector<AllocationInput> inputs = [] {
    std::vector<AllocationInput> r;
    const ev4wd::Maneuver wltc = ev4wd::load_maneuver("wltc-class3b");
    for (const auto& [t0, t1] : {std::pair{600.0, 616.0}, std::pair{790.0, 800.0}, std::pair{1535.0, 1545.0}}) {
      ev4wd::SimConfig cfg;
      cfg.maneuver = ev4wd::drive_cycle_window(wltc, t0, t1);
      cfg.vehicle = ev4wd::vehicle_a();
      cfg.strategy = "mpc-motor";
      ev4wd::Simulation sim(cfg);
      while (!sim.finished()) {
        const ev4wd::StepRecord& rec_step = sim.step();
        if (rec_step.step % 5 == 0) {
          r.push_back(sim.last_allocation_input());
        }
      }
    }
    return r;
  }();
  return inputs;
}

/// The inputs mpc-motor saw in a closed-loop run, and a sample of the QPs it solved.
const Recorded& recorded() {
  static const Recorded rec = [] {
    Recorded r;
    ev4wd::SimConfig cfg;
    cfg.maneuver = ev4wd::load_maneuver("accel-lanechange-decel");
    cfg.vehicle = ev4wd::vehicle_a();
    cfg.strategy = "mpc-motor";
    ev4wd::Simulation sim(cfg);
    const auto& mpc = dynamic_cast<const ev4wd::MpcMotorStrategy&>(sim.strategy());
    while (!sim.finished()) {
      const ev4wd::StepRecord& rec_step = sim.step();
      if (rec_step.step >= 1000 && rec_step.step % 5 == 0) {
        r.inputs.push_back(sim.last_allocation_input());
        if (rec_step.step % 500 == 0) {
          r.qps.push_back(mpc.last_problem());
        }
      }
    }
    return r;
  }();
  return rec;
}

/// The inputs mpc-total saw in a closed-loop run with vehicle-a-inv (accel-lanechange-decel), every 5th step.
const std::vector<AllocationInput>& total_inputs() {
  static const std::vector<AllocationInput> inputs = [] {
    std::vector<AllocationInput> r;
    ev4wd::SimConfig cfg;
    cfg.maneuver = ev4wd::load_maneuver("accel-lanechange-decel");
    cfg.vehicle = ev4wd::vehicle_a_inv();
    cfg.strategy = "mpc-total";
    ev4wd::Simulation sim(cfg);
    while (!sim.finished()) {
      const ev4wd::StepRecord& rec_step = sim.step();
      if (rec_step.step >= 1000 && rec_step.step % 5 == 0) {
        r.push_back(sim.last_allocation_input());
      }
    }
    return r;
  }();
  return inputs;
}

void report(benchmark::State& state, std::vector<double>& us) {
  std::sort(us.begin(), us.end());
  if (us.empty()) {
    return;
  }
  double sum = 0.0;
  for (const double x : us) {
    sum += x;
  }
  state.counters["mean_us"] = sum / static_cast<double>(us.size());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] =
      us[std::min(us.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(us.size())))];
  state.counters["max_us"] = us.back();
}

void BM_MpcMotorStep(benchmark::State& state) {
  const Recorded& rec = recorded();
  ev4wd::StrategyContext ctx{ev4wd::vehicle_a(), 1e-3};
  ctx.options["mpc.horizon"] = static_cast<double>(state.range(0));
  ev4wd::MpcMotorStrategy mpc(ctx);
  std::vector<double> us;
  us.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    const AllocationInput& in = rec.inputs[k++ % rec.inputs.size()];
    const auto t0 = std::chrono::steady_clock::now();
    ev4wd::AllocationOutput out = mpc.allocate(in);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out);
    if (us.size() < us.capacity()) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
  }
  report(state, us);
}
BENCHMARK(BM_MpcMotorStep)->Arg(6)->Arg(3)->Arg(10)->Unit(benchmark::kMicrosecond);

/// Times one allocation per benchmark iteration over `inputs` (cycled): the per-step distribution (report) and the
/// mean QP iterations per step.
void time_steps(benchmark::State& state, ev4wd::AllocationStrategy& mpc, const std::vector<AllocationInput>& inputs) {
  std::vector<double> us;
  us.reserve(1 << 20);
  std::size_t k = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    const AllocationInput& in = inputs[k++ % inputs.size()];
    const auto t0 = std::chrono::steady_clock::now();
    ev4wd::AllocationOutput out = mpc.allocate(in);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out);
    iterations += out.iterations;
    if (us.size() < us.capacity()) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
  }
  report(state, us);
  state.counters["mean_iterations"] = iterations / static_cast<double>(std::max<std::size_t>(k, 1));
}

/// range(0): 0 accel-lanechange-decel, 1 the WLTC's saturated stretches; range(1): 1 the default formulation
/// (current polygon, torque rows), 0 seed 000's eq. 17 boxes without torque rows.
void BM_MpcMotorFormulation(benchmark::State& state) {
  const std::vector<AllocationInput>& inputs = state.range(0) == 0 ? recorded().inputs : wltc_saturated_inputs();
  ev4wd::StrategyContext ctx{ev4wd::vehicle_a(), 1e-3};
  if (state.range(1) == 0) {
    ctx.options["mpc.current_polygon_sides"] = 0;
    ctx.options["mpc.drive_torque_limits"] = 0;
  }
  ev4wd::MpcMotorStrategy mpc(ctx);
  time_steps(state, mpc, inputs);
}
BENCHMARK(BM_MpcMotorFormulation)
    ->ArgsProduct({{0, 1}, {1, 0}})
    ->ArgNames({"wltc", "polygon"})
    ->Unit(benchmark::kMicrosecond);

/// range(0): 0 mpc-motor, 1 mpc-total; range(1): 0 accel-lanechange-decel with vehicle-a-inv (mpc-total's inputs),
/// 1 the WLTC's saturated stretches (vehicle-a). Both strategies see vehicle-a-inv's parameters.
void BM_MpcTotalAgainstMotor(benchmark::State& state) {
  const std::vector<AllocationInput>& inputs = state.range(1) == 0 ? total_inputs() : wltc_saturated_inputs();
  const ev4wd::StrategyContext ctx{ev4wd::vehicle_a_inv(), 1e-3};
  std::unique_ptr<ev4wd::AllocationStrategy> mpc;
  if (state.range(0) == 0) {
    mpc = std::make_unique<ev4wd::MpcMotorStrategy>(ctx);
  } else {
    mpc = std::make_unique<ev4wd::MpcTotalStrategy>(ctx);
  }
  time_steps(state, *mpc, inputs);
}
BENCHMARK(BM_MpcTotalAgainstMotor)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"total", "wltc"})
    ->Unit(benchmark::kMicrosecond);

void BM_IpoptSameQp(benchmark::State& state) {
  const Recorded& rec = recorded();
  std::vector<double> us;
  std::size_t k = 0;
  for (auto _ : state) {
    const ev4wd::qp::Problem& p = rec.qps[k++ % rec.qps.size()];
    const auto t0 = std::chrono::steady_clock::now();
    auto r = ev4wd::qp::testing::solve_with_ipopt(p, 1e-8);  // non-const: DoNotOptimize(const T&) is deprecated
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r);
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  report(state, us);
}
BENCHMARK(BM_IpoptSameQp)->Unit(benchmark::kMicrosecond)->Iterations(40);

}  // namespace

BENCHMARK_MAIN();

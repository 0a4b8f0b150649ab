// One mpc-motor step at H = 6 (discretisation, condensing, warm-started QP solve) on the inputs of a real run of
// accel-lanechange-decel, and Ipopt on the same QPs in the same run for the ratio. Per-call times are recorded and
// reported as median / p99 / max counters (Google Benchmark's own mean is over its iterations).
// BM_MpcMotorFormulation compares, in the same run, the drive-limit formulation (current polygon and torque rows,
// the default) with seed 000's eq. 17 boxes, on the inputs of accel-lanechange-decel and of the WLTC class 3b's
// saturated stretches (hard accelerations and brakings of vehicle-a).
// BM_MpcTotalAgainstMotor runs mpc-motor and mpc-total (alloc/mpc_total.hpp) in the same run on the same inputs:
// those mpc-total saw in closed loop on accel-lanechange-decel with vehicle-a-inv (inverter losses on), and on the
// WLTC's saturated stretches; the ratio of the two is the cost of the total-loss terms and the friction circle.
// --profile[=wltc|nedc|total]: the step profile instead of the benchmarks (run_profile() below; docs/qp-solver.md, "The
// MPC step").
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <string_view>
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

// --- Profile mode (bench_mpc_motor --profile): where a step's time goes, and the step before and after -----------
//
// Every step of closed-loop runs (not every 5th: the warm start depends on the step before) is replayed through two
// strategies of the same kind, interleaved step by step (which goes first alternates): the reference path
// (mpc.incremental = 0, mpc.warm_active_set = 0: every map, the Hessian and its factor rebuilt, the warm-start
// active set shifted by one step, as before) and the default one. Both record their step profile
// (MpcMotorStrategy::set_profiling); wall time per step, and the thread's CPU time (a wall time far above the CPU
// time is the machine, not the step).

/// Every step's input of a closed-loop run of `strategy` over `maneuver` (optionally a window of a drive cycle).
std::vector<AllocationInput> every_step(const std::string& maneuver, const ev4wd::VehicleParams& vehicle,
                                        const std::string& strategy, double t0, double t1) {
  std::vector<AllocationInput> r;
  ev4wd::SimConfig cfg;
  const ev4wd::Maneuver m = ev4wd::load_maneuver(maneuver);
  cfg.maneuver = t1 > t0 ? ev4wd::drive_cycle_window(m, t0, t1) : m;
  cfg.vehicle = vehicle;
  cfg.strategy = strategy;
  ev4wd::Simulation sim(cfg);
  while (!sim.finished()) {
    (void)sim.step();
    r.push_back(sim.last_allocation_input());
  }
  return r;
}

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

enum Kind : std::size_t { kQuiet, kActive, kSaturated, kFastSpeed, kKept, kKinds };
constexpr std::array<std::string_view, kKinds> kKindNames{"no active constraint", "active constraints", "saturated",
                                                          "speed changing fast", "maps kept (speed unchanged)"};

struct PhaseSums {
  std::size_t steps = 0;
  double total = 0.0;
  std::array<double, 11> phase{};  // prediction, cost, constraints, warm, solve, output; check, chol, warm set, it, fin
  double iterations = 0.0;
  double active = 0.0;
  void add(const ev4wd::MpcStepProfile& p, double wall, int it, int act) {
    ++steps;
    active += act;
    total += wall;
    iterations += it;
    const std::array<double, 11> v{
        p.prediction_us,   p.cost_us,         p.constraints_us,      p.warm_start_us,      p.solve_us,
        p.output_us,       p.solver.check_us, p.solver.factorise_us, p.solver.warm_set_us, p.solver.iterations_us,
        p.solver.finish_us};
    for (std::size_t i = 0; i < v.size(); ++i) phase[i] += v[i];
  }
};

struct Stats {
  double mean = 0.0, p50 = 0.0, p99 = 0.0, max = 0.0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  s.p50 = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(v.size())))];
  s.max = v.back();
  return s;
}

void profile_source(const char* label, const std::vector<AllocationInput>& inputs, const ev4wd::StrategyContext& ctx,
                    bool total) {
  auto make = [&](bool reference) -> std::unique_ptr<ev4wd::MpcMotorStrategy> {
    ev4wd::StrategyContext c = ctx;
    if (reference) {
      c.options["mpc.incremental"] = 0;
      c.options["mpc.warm_active_set"] = 0;
    }
    std::unique_ptr<ev4wd::MpcMotorStrategy> s;
    if (total) {
      s = std::make_unique<ev4wd::MpcTotalStrategy>(c);
    } else {
      s = std::make_unique<ev4wd::MpcMotorStrategy>(c);
    }
    s->set_profiling(true);
    return s;
  };
  std::array<std::unique_ptr<ev4wd::MpcMotorStrategy>, 2> mpc{make(true), make(false)};
  std::array<std::vector<double>, 2> wall;
  std::array<std::vector<double>, 2> cpu;
  std::array<std::vector<double>, 2> its;
  std::array<std::array<PhaseSums, kKinds>, 2> sums{};
  double max_torque_gap = 0.0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const AllocationInput& in = inputs[k];
    double dw = 0.0;
    if (k > 0) {
      for (std::size_t j = 0; j < ev4wd::kWheels; ++j) {
        dw = std::max(dw, std::abs(in.wheels[j].omega_rad_s - inputs[k - 1].wheels[j].omega_rad_s));
      }
    }
    std::array<ev4wd::AllocationOutput, 2> out;
    for (std::size_t o = 0; o < 2; ++o) {
      const std::size_t p = (k + o) % 2;  // alternate which path goes first
      const double c0 = thread_cpu_us();
      const auto t0 = std::chrono::steady_clock::now();
      out[p] = mpc[p]->allocate(in);
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = thread_cpu_us();
      benchmark::DoNotOptimize(out[p]);
      wall[p].push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      cpu[p].push_back(c1 - c0);
      its[p].push_back(out[p].iterations);
    }
    for (std::size_t j = 0; j < ev4wd::kWheels; ++j) {
      max_torque_gap = std::max(max_torque_gap, std::abs(out[0].torque_planned_nm[j] - out[1].torque_planned_nm[j]));
    }
    // The step's kind, from the default path's answer.
    const bool saturated = (out[1].status & ev4wd::alloc_status::kSaturated) != 0 ||
                           std::any_of(out[1].saturated.begin(), out[1].saturated.end(), [](bool b) { return b; });
    Kind kind = kQuiet;
    if (saturated) {
      kind = kSaturated;
    } else if (dw > 0.02) {  // rad/s per step: above about 20 m/s^2 of wheel-speed change at R = 0.3 m
      kind = kFastSpeed;
    } else if (mpc[1]->solver().info().active_constraints > 0) {
      kind = kActive;
    }
    for (std::size_t p = 0; p < 2; ++p) {
      const int act = mpc[p]->solver().info().active_constraints;
      sums[p][kind].add(mpc[p]->profile(), wall[p].back(), out[p].iterations, act);
      if (mpc[1]->profile().maps_reused) {
        sums[p][kKept].add(mpc[p]->profile(), wall[p].back(), out[p].iterations, act);
      }
    }
  }
  std::printf("\n### %s (%zu steps), %s\n\n", label, inputs.size(), total ? "mpc-total" : "mpc-motor");
  std::printf(
      "| path | mean | p50 | p99 | max | CPU p99.9 / max | steps > 100 us (of them CPU < half the wall time) | QP "
      "iterations mean / p99 / max |\n|---|---|---|---|---|---|---|---|\n");
  std::array<Stats, 2> w{stats(wall[0]), stats(wall[1])};
  for (std::size_t p = 0; p < 2; ++p) {
    const Stats c = stats(cpu[p]);
    const Stats it = stats(its[p]);
    std::vector<double> sorted = cpu[p];
    std::sort(sorted.begin(), sorted.end());
    const double c999 =
        sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(0.999 * static_cast<double>(sorted.size())))];
    std::size_t slow = 0;
    std::size_t stalled = 0;
    for (std::size_t k = 0; k < wall[p].size(); ++k) {
      if (wall[p][k] > 100.0) {
        ++slow;
        stalled += cpu[p][k] < 0.5 * wall[p][k] ? 1U : 0U;
      }
    }
    std::printf("| %s | %.2f | %.2f | %.2f | %.1f | %.1f / %.1f | %zu (%zu) | %.2f / %.0f / %.0f |\n",
                p == 0 ? "reference" : "default", w[p].mean, w[p].p50, w[p].p99, w[p].max, c999, c.max, slow, stalled,
                it.mean, it.p99, it.max);
  }
  std::printf("| reference / default | %.2fx | %.2fx | %.2fx | | | | |\n", w[0].mean / w[1].mean, w[0].p50 / w[1].p50,
              w[0].p99 / w[1].p99);
  std::printf("\nlargest planned-torque difference between the paths: %.3g N m\n\n", max_torque_gap);
  std::printf(
      "| kind | path | steps | step | prediction | cost | constraints | warm start | solve (check / Cholesky / warm "
      "set "
      "/ iterations / finish) | output | QP iterations | active set "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t kd = 0; kd < kKinds; ++kd) {
    for (std::size_t p = 0; p < 2; ++p) {
      const PhaseSums& ps = sums[p][kd];
      if (ps.steps == 0) continue;
      const double n = static_cast<double>(ps.steps);
      const auto& ph = ps.phase;
      std::printf(
          "| %s | %s | %zu | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f (%.2f / %.2f / %.2f / %.2f / %.2f) | %.2f | "
          "%.2f | %.1f |\n",
          std::string(kKindNames[kd]).c_str(), p == 0 ? "reference" : "default", ps.steps, ps.total / n, ph[0] / n,
          ph[1] / n, ph[2] / n, ph[3] / n, ph[4] / n, ph[6] / n, ph[7] / n, ph[8] / n, ph[9] / n, ph[10] / n, ph[5] / n,
          ps.iterations / n, ps.active / n);
    }
  }
  std::fflush(stdout);
}

/// `only`: empty for every source, else "wltc" (the WLTC windows, both strategies), "nedc" (mpc-motor) or "total"
/// (mpc-total's two sources).
int run_profile(std::string_view only) {
  const ev4wd::StrategyContext a{ev4wd::vehicle_a(), 1e-3};
  const ev4wd::StrategyContext a_inv{ev4wd::vehicle_a_inv(), 1e-3};
  std::vector<AllocationInput> wltc;
  if (only != "nedc") {
    for (const auto& [t0, t1] : {std::pair{600.0, 616.0}, std::pair{790.0, 800.0}, std::pair{965.0, 975.0},
                                 std::pair{1395.0, 1405.0}, std::pair{1535.0, 1545.0}}) {
      const std::vector<AllocationInput> w = every_step("wltc-class3b", ev4wd::vehicle_a(), "mpc-motor", t0, t1);
      wltc.insert(wltc.end(), w.begin(), w.end());
    }
    if (only != "total") {
      profile_source("WLTC class 3b, t 600-616, 790-800, 965-975, 1395-1405, 1535-1545 s, vehicle-a", wltc, a, false);
    }
  }
  if (only == "total") {
    const std::vector<AllocationInput> alc_inv =
        every_step("accel-lanechange-decel", ev4wd::vehicle_a_inv(), "mpc-total", 0.0, 0.0);
    profile_source("accel-lanechange-decel, vehicle-a-inv", alc_inv, a_inv, true);
    profile_source("WLTC windows as above, vehicle-a-inv parameters", wltc, a_inv, true);
    return 0;
  }
  if (only == "wltc") {
    profile_source("WLTC windows as above, vehicle-a-inv parameters", wltc, a_inv, true);
    return 0;
  }
  const std::vector<AllocationInput> nedc = every_step("nedc", ev4wd::vehicle_a(), "mpc-motor", 0.0, 0.0);
  profile_source("NEDC, vehicle-a", nedc, a, false);
  if (only == "nedc") {
    return 0;
  }
  const std::vector<AllocationInput> alc =
      every_step("accel-lanechange-decel", ev4wd::vehicle_a(), "mpc-motor", 0.0, 0.0);
  profile_source("accel-lanechange-decel, vehicle-a", alc, a, false);
  const std::vector<AllocationInput> alc_inv =
      every_step("accel-lanechange-decel", ev4wd::vehicle_a_inv(), "mpc-total", 0.0, 0.0);
  profile_source("accel-lanechange-decel, vehicle-a-inv", alc_inv, a_inv, true);
  profile_source("WLTC windows as above, vehicle-a-inv parameters", wltc, a_inv, true);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg(argv[i]);
    if (arg == "--profile") {
      return run_profile("");
    }
    if (arg.starts_with("--profile=")) {
      return run_profile(arg.substr(10));
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

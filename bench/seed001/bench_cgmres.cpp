// One C/GMRES update of seed 001's MPCA (4 slip states, 2 free torques after eq. 26, Np = 6, kmax = 4), and the
// other per-sample components. Per-update latency percentiles are reported as counters (p50_ns, p99_ns, max_ns).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "alloc/mpca_slip_problem.hpp"
#include "control/lqr_dyc.hpp"
#include "estimation/slip_estimator.hpp"
#include "mpca_slip_sample.hpp"
#include "solver/cgmres.hpp"

namespace {

using namespace ev4wd;

constexpr int kNp = 6;
using test_inputs::kSpeed80kmh_m_s;
using Solver = Cgmres<MpcaSlipProblem, kNp>;

MpcaSlipData cornering_data() {
  return test_inputs::mpca_cornering_data();
}

void add_percentiles(benchmark::State& state, std::vector<double>& ns) {
  if (ns.empty()) return;
  std::sort(ns.begin(), ns.end());
  const auto at = [&](double q) { return ns[static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1))]; };
  state.counters["p50_ns"] = at(0.5);
  state.counters["p99_ns"] = at(0.99);
  state.counters["max_ns"] = ns.back();
}

// Closed loop on the slip model: each iteration = set_data (new T_prev, new sample) + one C/GMRES update.
void BM_MpcaCgmresUpdate(benchmark::State& state) {
  CgmresSettings s;
  s.horizon_s = kNp * 0.01;
  s.sample_time_s = 0.01;
  s.zeta_1_s = 100.0;
  s.kmax = static_cast<int>(state.range(0));
  MpcaSlipProblem problem;
  MpcaSlipData data = cornering_data();
  problem.set_data(data);
  Solver solver(problem, s);
  MpcaSlipProblem::X x(0.008, 0.006, 0.010, 0.009);
  const MpcaSlipProblem::U u0 = solver.problem().kkt_initial_input(x);
  Solver::Stacked stacked;
  for (int i = 0; i < kNp; ++i) stacked.segment<2>(2 * i) = u0;
  solver.set_stacked_input(0.0, stacked);
  std::vector<double> ns;
  ns.reserve(1 << 20);
  double t = 0.0;
  int k = 0;
  double failures = 0.0;
  for (auto _ : state) {
    // Vary the demand slowly so the solver keeps working (a lane change's yaw moment).
    data.yaw_moment_nm = 600.0 * std::sin(0.5 * t);
    const auto t0 = std::chrono::steady_clock::now();
    solver.problem().set_data(data);
    CgmresInfo info = solver.update(t, x);  // non-const: Benchmark 1.9 deprecates DoNotOptimize(const T&)
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(info);
    if (info.status != CgmresStatus::kOk) failures += 1.0;
    const MpcaSlipProblem::Torques tq = solver.problem().torques(solver.input());
    for (std::size_t i = 0; i < kWheels; ++i) data.torque_prev_nm[i] = tq[static_cast<int>(i)];
    x += solver.problem().f(t, x, solver.input()) * 0.01;
    t += 0.01;
    if (++k > 1000) {  // restart the episode now and then so the state stays realistic
      k = 0;
      t = 0.0;
      x = MpcaSlipProblem::X(0.008, 0.006, 0.010, 0.009);
      data = cornering_data();
      solver.problem().set_data(data);
      solver.set_stacked_input(0.0, stacked);
    }
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  add_percentiles(state, ns);
  state.counters["failures"] = failures;
}
BENCHMARK(BM_MpcaCgmresUpdate)->Arg(4)->Arg(12);

void BM_LqrDycStepNoReschedule(benchmark::State& state) {
  const LqrDyc ctl{LqrDycParams{}};
  LqrGainSchedule sched;
  LqrDycInput in{kSpeed80kmh_m_s, 0.01, 0.2, 0.03, 0.85, 0.5};
  for (auto _ : state) {
    in.yaw_rate_rad_s += 1e-9;
    benchmark::DoNotOptimize(ctl.step(in, sched));
  }
}
BENCHMARK(BM_LqrDycStepNoReschedule);

void BM_LqrDycRiccatiSolve(benchmark::State& state) {
  const LqrDyc ctl{LqrDycParams{}};
  double vx = 10.0;
  for (auto _ : state) {
    vx = vx > 40.0 ? 10.0 : vx + 0.5;
    benchmark::DoNotOptimize(ctl.compute_gains(vx, 0.85, 0.0));
  }
}
BENCHMARK(BM_LqrDycRiccatiSolve);

void BM_SlipEstimatorStep(benchmark::State& state) {
  const SlipEstimator est{SlipEstimatorParams{}};
  SlipEstimatorState st = est.initial_state();
  SlipEstimatorInput in;
  in.vx_m_s = kSpeed80kmh_m_s;
  in.torque_nm.fill(300.0);
  in.omega_rad_s.fill(kSpeed80kmh_m_s * 1.01 / 0.308);
  for (auto _ : state) {
    in.omega_rad_s[0] += 1e-6;
    benchmark::DoNotOptimize(est.step(in, 1e-3, st));
  }
}
BENCHMARK(BM_SlipEstimatorStep);

}  // namespace

BENCHMARK_MAIN();

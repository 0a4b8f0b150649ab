// QP solver benchmark: the MPC family (warm-started from the shifted previous solution, as the controller runs it)
// and random QPs; per-solve times are recorded to report median / p99, and Ipopt is timed on the same QPs.
// Run: build/bin/bench_solver --benchmark_counters_tabular=true   (docs/qp-solver.md has the numbers)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#include <vector>

#include "ipopt_reference.hpp"
#include "mpc_qp_family.hpp"
#include "random_qp.hpp"
#include "solver/qp.hpp"

namespace ev4wd::qp::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMpcSteps = 3000;
constexpr int kIpoptEvery = 60;  // Ipopt is ~1000x slower: time it on every 60th QP of the same run
constexpr int kRandomProblems = 400;

double percentile_us(std::vector<double> t_s, double q) {
  if (t_s.empty()) return 0.0;
  std::sort(t_s.begin(), t_s.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(t_s.size() - 1) + 0.5);
  return 1e6 * t_s[std::min(i, t_s.size() - 1)];
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// CPU time of this thread: on the shared (often overloaded) build machine, wall time includes preemption.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// What a benchmark's solves measured: our wall and CPU time per solve, Ipopt's on the sampled problems, and how
/// far our objective was from Ipopt's.
struct Timings {
  std::vector<double> ours_s;
  std::vector<double> ours_cpu_s;
  std::vector<double> ipopt_s;
  double iterations = 0.0;
  double max_obj_diff = 0.0;

  /// One timed solve (the benchmark's manual time); false, with the benchmark skipped, if it did not solve.
  bool solve(benchmark::State& state, Solver& solver, const Problem& p, const WarmStart& ws) {
    const double cpu_start = thread_cpu_s();
    const auto start = Clock::now();
    const Error e = solver.solve(p, ws);
    const double t = seconds_since(start);
    ours_cpu_s.push_back(thread_cpu_s() - cpu_start);
    state.SetIterationTime(t);
    if (e != Error::kOk || solver.info().status != Status::kSolved) {
      state.SkipWithError("solve failed");
      return false;
    }
    ours_s.push_back(t);
    iterations += solver.info().iterations;
    return true;
  }

  /// The same problem solved by Ipopt (timed), its objective against ours.
  void compare_with_ipopt(const Problem& p, double our_objective) {
    const auto ipopt_start = Clock::now();
    const testing::IpoptResult ref = testing::solve_with_ipopt(p, 1e-8);
    ipopt_s.push_back(seconds_since(ipopt_start));
    const double diff = std::abs(ref.objective - our_objective) / std::max(1.0, std::abs(ref.objective));
    max_obj_diff = std::max(max_obj_diff, diff);
  }

  void report(benchmark::State& state) const {
    const double median = percentile_us(ours_s, 0.5);
    state.counters["cpu_median_us"] = percentile_us(ours_cpu_s, 0.5);
    state.counters["cpu_p99_us"] = percentile_us(ours_cpu_s, 0.99);
    state.counters["median_us"] = median;
    state.counters["p99_us"] = percentile_us(ours_s, 0.99);
    state.counters["max_us"] = percentile_us(ours_s, 1.0);
    state.counters["iters_mean"] = iterations / static_cast<double>(ours_s.size());
    if (!ipopt_s.empty()) {
      const double ipopt_median = percentile_us(ipopt_s, 0.5);
      state.counters["ipopt_median_us"] = ipopt_median;
      state.counters["ipopt_over_ours"] = ipopt_median / median;
      state.counters["max_obj_rel_diff"] = max_obj_diff;
    }
  }
};

// The MPC loop: each step the family moves on, the warm start is the shifted previous solution (or none).
void run_mpc(benchmark::State& state, bool warm, bool check_data = true) {
  const int facets = static_cast<int>(state.range(0));
  MpcQpFamily family(facets, 42);
  const Eigen::Index n = MpcQpFamily::kN;
  const Eigen::Index m = family.rows();
  Solver solver;
  Settings settings;
  settings.check_data = check_data;
  if (solver.setup(n, m, settings) != Error::kOk) {
    state.SkipWithError("setup failed");
    return;
  }
  Eigen::VectorXd warm_x = Eigen::VectorXd::Zero(n);
  std::vector<ActiveState> warm_bounds(static_cast<std::size_t>(n), ActiveState::kInactive);
  std::vector<ActiveState> warm_rows(static_cast<std::size_t>(m), ActiveState::kInactive);
  Timings timings;
  timings.ours_s.reserve(kMpcSteps);
  double active = 0.0;
  int step = 0;
  bool have_previous = false;
  for (auto _ : state) {
    const WarmStart ws = (warm && have_previous) ? WarmStart{&warm_x, warm_bounds, warm_rows} : WarmStart{};
    if (!timings.solve(state, solver, family.problem(), ws)) {
      return;
    }
    active += solver.info().active_constraints;
    if (step % kIpoptEvery == 0) {
      timings.compare_with_ipopt(family.problem(), solver.info().objective);
    }
    family.shift(solver.solution(), &warm_x, &warm_bounds, &warm_rows);
    have_previous = true;
    family.step(solver.solution().x.head(MpcQpFamily::kInputs));
    ++step;
  }
  timings.report(state);
  state.counters["active_mean"] = active / static_cast<double>(timings.ours_s.size());
  state.counters["m"] = static_cast<double>(m);
}

void BM_MpcWarm(benchmark::State& state) {
  run_mpc(state, true);
}
void BM_MpcCold(benchmark::State& state) {
  run_mpc(state, false);
}
void BM_MpcWarmNoDataCheck(benchmark::State& state) {
  run_mpc(state, true, false);
}

// Random dense QPs (random_qp.hpp): cold, and warm from the solution of a neighbour (cost perturbed).
void run_random(benchmark::State& state, bool warm) {
  const Eigen::Index n = state.range(0);
  const Eigen::Index m = state.range(1);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Problem> problems;
  std::vector<Problem> neighbours;
  for (int i = 0; i < kRandomProblems; ++i) {
    problems.push_back(testing::random_qp(rng, n, m));
    Problem next = problems.back();
    for (Eigen::Index k = 0; k < n; ++k) next.f(k) += 0.1 * g(rng);
    neighbours.push_back(next);
  }
  Solver solver;
  if (solver.setup(n, m) != Error::kOk) {
    state.SkipWithError("setup failed");
    return;
  }
  Timings timings;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i % problems.size();
    if (warm) solver.solve(problems[k]);
    const Problem& p = warm ? neighbours[k] : problems[k];
    const WarmStart ws = warm ? solver.warm_start_from_last() : WarmStart{};
    if (!timings.solve(state, solver, p, ws)) {
      return;
    }
    if (i < 40 && !warm) {
      timings.compare_with_ipopt(p, solver.info().objective);
    }
    ++i;
  }
  timings.report(state);
}

void BM_RandomCold(benchmark::State& state) {
  run_random(state, false);
}
void BM_RandomWarm(benchmark::State& state) {
  run_random(state, true);
}

BENCHMARK(BM_MpcWarm)->Arg(4)->Arg(8)->Iterations(kMpcSteps)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcWarmNoDataCheck)->Arg(4)->Arg(8)->Iterations(kMpcSteps)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcCold)->Arg(4)->Arg(8)->Iterations(kMpcSteps)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RandomCold)
    ->Args({48, 100})
    ->Args({24, 0})
    ->Args({60, 150})
    ->Iterations(2000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RandomWarm)->Args({48, 100})->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace ev4wd::qp::bench

BENCHMARK_MAIN();

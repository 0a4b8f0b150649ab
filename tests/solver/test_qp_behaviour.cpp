// Solver behaviour by problem kind: errors, infeasibility, degenerate constraints, iteration cap, warm start.
#include <gtest/gtest.h>

#include <random>

#include "ipopt_reference.hpp"
#include "qp_checks.hpp"
#include "random_qp.hpp"
#include "solver/qp.hpp"

namespace ev4wd::qp {
namespace {

using testing::relative_difference;
using testing::scaled_violation;

// min 0.5 |x|^2 - x1 - x2 over x1 + x2 >= 3, x <= 1: the row needs x1 + x2 >= 3 but the box gives at most 2.
Problem contradictory_triangle() {
  Problem p = Problem::zeros(2, 1);
  p.f << -1.0, -1.0;
  p.a << 1.0, 1.0;
  p.l << 3.0;
  p.ub << 1.0, 1.0;
  return p;
}

TEST(QpErrors, SolveBeforeSetupIsAnError) {
  Solver s;
  EXPECT_EQ(s.solve(Problem::zeros(2, 0)), Error::kNotSetUp);
}

TEST(QpErrors, BadSettingsAndDimensionsAreRefusedAtSetup) {
  Solver s;
  Settings bad;
  bad.max_iterations = 0;
  EXPECT_EQ(s.setup(3, 1, bad), Error::kInvalidSettings);
  bad = Settings{};
  bad.tol_primal = -1.0;
  EXPECT_EQ(s.setup(3, 1, bad), Error::kInvalidSettings);
  bad = Settings{};
  bad.tol_rank = 1.0;
  EXPECT_EQ(s.setup(3, 1, bad), Error::kInvalidSettings);
  EXPECT_EQ(s.setup(0, 1), Error::kInvalidDimension);
  EXPECT_EQ(s.setup(3, -1), Error::kInvalidDimension);
  EXPECT_FALSE(s.is_set_up());
}

TEST(QpErrors, BadDataIsAnErrorNotAStatus) {
  Solver s;
  ASSERT_EQ(s.setup(2, 1), Error::kOk);
  const Problem good = contradictory_triangle();
  EXPECT_EQ(s.solve(Problem::zeros(3, 1)), Error::kDimensionMismatch);
  Problem p = good;
  p.h(0, 0) = std::nan("");
  EXPECT_EQ(s.solve(p), Error::kNonFiniteData);
  p = good;
  p.a(0, 1) = kInf;
  EXPECT_EQ(s.solve(p), Error::kNonFiniteData);
  p = good;
  p.l(0) = 2.0;
  p.u(0) = 1.0;
  EXPECT_EQ(s.solve(p), Error::kInvalidBounds);
  p = good;
  p.lb(1) = 2.0;
  EXPECT_EQ(s.solve(p), Error::kInvalidBounds);
  p = good;
  p.h(0, 1) = 0.5;
  EXPECT_EQ(s.solve(p), Error::kNotSymmetric);
  p = good;
  p.h << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3, -1
  EXPECT_EQ(s.solve(p), Error::kNotPositiveDefinite);
  p = good;
  p.h << 1.0, 1.0, 1.0, 1.0;  // singular: only convex, not strictly
  EXPECT_EQ(s.solve(p), Error::kNotPositiveDefinite);
  const Eigen::VectorXd wrong_x = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(s.solve(good, WarmStart{&wrong_x, {}, {}}), Error::kDimensionMismatch);
}

TEST(QpInfeasible, ContradictoryRowAndBoxIsInfeasible) {
  Solver s;
  ASSERT_EQ(s.setup(2, 1), Error::kOk);
  ASSERT_EQ(s.solve(contradictory_triangle()), Error::kOk);
  EXPECT_EQ(s.info().status, Status::kInfeasible);
}

TEST(QpInfeasible, ContradictoryEqualitiesAreInfeasible) {
  Problem p = Problem::zeros(3, 2);
  p.a << 1.0, 1.0, 0.0, 1.0, 1.0, 0.0;
  p.l << 1.0, 2.0;
  p.u = p.l;
  Solver s;
  ASSERT_TRUE(testing::sets_up_and_solves(s, p));
  EXPECT_EQ(s.info().status, Status::kInfeasible);
}

TEST(QpInfeasible, RandomContradictoryProblemsAreInfeasibleForUsAndIpopt) {
  std::mt19937_64 rng(7);
  testing::RandomSize size(2, 40, 2, 80);
  for (int trial = 0; trial < 60; ++trial) {
    const auto [n, m] = size(rng);
    const Problem p = testing::random_infeasible_qp(rng, n, m);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " n " << n << " m " << m);
    Solver s;
    ASSERT_TRUE(testing::sets_up_and_solves(s, p));
    EXPECT_EQ(s.info().status, Status::kInfeasible);
    if (trial < 10) {
      EXPECT_FALSE(testing::solve_with_ipopt(p).converged);
    }
  }
}

TEST(QpDegenerate, DuplicatedAndRedundantRowsGiveTheSameSolution) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Index n = 10 + trial % 20;
    const Eigen::Index m = 20;
    const Problem base = testing::random_qp(rng, n, m);
    // Each row three times, plus every equality as the sum of two copies of itself, scaled.
    Problem p = Problem::zeros(n, 4 * m);
    p.h = base.h;
    p.f = base.f;
    p.lb = base.lb;
    p.ub = base.ub;
    for (Eigen::Index i = 0; i < m; ++i) {
      for (Eigen::Index c = 0; c < 3; ++c) {
        p.a.row(3 * i + c) = base.a.row(i);
        p.l(3 * i + c) = base.l(i);
        p.u(3 * i + c) = base.u(i);
      }
      p.a.row(3 * m + i) = 2.0 * base.a.row(i);
      p.l(3 * m + i) = 2.0 * base.l(i);
      p.u(3 * m + i) = 2.0 * base.u(i);
    }
    Solver s0;
    Solver s1;
    ASSERT_EQ(s0.setup(n, m), Error::kOk);
    ASSERT_EQ(s1.setup(n, 4 * m), Error::kOk);
    ASSERT_EQ(s0.solve(base), Error::kOk);
    ASSERT_EQ(s1.solve(p), Error::kOk);
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    ASSERT_EQ(s0.info().status, Status::kSolved);
    ASSERT_EQ(s1.info().status, Status::kSolved);
    EXPECT_LE(relative_difference(s1.info().objective, s0.info().objective), 1e-9);
    EXPECT_LE((s1.solution().x - s0.solution().x).lpNorm<Eigen::Infinity>(), 1e-7);
    EXPECT_LE(scaled_violation(p, s1.solution().x), 1e-8);
  }
}

TEST(QpDegenerate, ManyConstraintsThroughTheOptimumDoNotCycle) {
  // min 0.5 |x - (2, 2)|^2 with 30 half-planes all passing through (1, 1) (a degenerate vertex).
  constexpr int kRows = 30;
  Problem p = Problem::zeros(2, kRows);
  p.f << -2.0, -2.0;
  for (int i = 0; i < kRows; ++i) {
    const double angle = 0.05 + 1.4 * i / kRows;  // normals in the first quadrant
    p.a(i, 0) = std::cos(angle);
    p.a(i, 1) = std::sin(angle);
    p.u(i) = p.a(i, 0) + p.a(i, 1);
  }
  Solver s;
  ASSERT_TRUE(testing::sets_up_and_solves(s, p));
  EXPECT_EQ(s.info().status, Status::kSolved);
  EXPECT_NEAR(s.solution().x(0), 1.0, 1e-9);
  EXPECT_NEAR(s.solution().x(1), 1.0, 1e-9);
  EXPECT_LE(s.info().iterations, 2 * kRows);
}

TEST(QpDegenerate, ZeroRowIsHarmlessWhenSatisfied) {
  Problem p = Problem::zeros(2, 2);
  p.f << -1.0, 1.0;
  p.a << 0.0, 0.0, 1.0, 0.0;
  p.l << -1.0, -kInf;
  p.u << 1.0, 0.5;
  Solver s;
  ASSERT_TRUE(testing::sets_up_and_solves(s, p));
  EXPECT_EQ(s.info().status, Status::kSolved);
  EXPECT_NEAR(s.solution().x(0), 0.5, 1e-12);
  EXPECT_NEAR(s.solution().x(1), -1.0, 1e-12);
  EXPECT_NEAR(s.solution().y(1), 0.5, 1e-12);  // upper side active: positive dual
}

/// A random 40 x 100 QP that needs more than 3 active-set changes, solved in full by `full`.
Problem needs_iterations(Solver& full) {
  std::mt19937_64 rng(3);
  Problem p = testing::random_qp(rng, 40, 100);
  EXPECT_EQ(full.setup(40, 100), Error::kOk);
  EXPECT_EQ(full.solve(p), Error::kOk);
  EXPECT_GT(full.info().iterations, 3);
  return p;
}

TEST(QpIterationCap, MaxIterationsIsHonoured) {
  Solver full;
  const Problem p = needs_iterations(full);
  Settings capped;
  capped.max_iterations = 3;
  Solver s;
  ASSERT_EQ(s.setup(40, 100, capped), Error::kOk);
  ASSERT_EQ(s.solve(p), Error::kOk);
  EXPECT_EQ(s.info().status, Status::kMaxIterations);
  EXPECT_EQ(s.info().iterations, 3);
}

TEST(QpTimeLimit, ASpentTimeBudgetEndsTheSolveWithItsStatus) {
  Solver full;
  const Problem p = needs_iterations(full);
  // A budget of a nanosecond is spent before the first active-set change can be made.
  Settings budget;
  budget.max_time_us = 1e-3;
  Solver s;
  ASSERT_EQ(s.setup(40, 100, budget), Error::kOk);
  ASSERT_EQ(s.solve(p), Error::kOk);
  EXPECT_EQ(s.info().status, Status::kTimeLimit);
  EXPECT_LT(s.info().iterations, full.info().iterations);
  EXPECT_TRUE(s.solution().x.allFinite());
  // A budget far beyond the solve's need gives the answer without one.
  budget.max_time_us = 1e7;
  ASSERT_EQ(s.setup(40, 100, budget), Error::kOk);
  ASSERT_EQ(s.solve(p), Error::kOk);
  EXPECT_EQ(s.info().status, Status::kSolved);
  EXPECT_EQ(s.solution().x, full.solution().x);
  Settings bad;
  bad.max_time_us = -1.0;
  EXPECT_EQ(s.setup(40, 100, bad), Error::kInvalidSettings);
  EXPECT_EQ(to_string(Status::kTimeLimit), "time_limit");
}

TEST(QpFactorisationReuse, AnUnchangedHessianKeepsItsFactorAndGivesTheSameAnswer) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p = testing::random_qp(rng, 30, 60);
  Settings no_reuse;
  no_reuse.reuse_factorisation = false;
  Solver reuse;
  Solver fresh;
  ASSERT_EQ(reuse.setup(30, 60), Error::kOk);
  ASSERT_EQ(fresh.setup(30, 60, no_reuse), Error::kOk);
  for (int step = 0; step < 20; ++step) {
    SCOPED_TRACE(::testing::Message() << "step " << step);
    // New cost and bounds every step, a new Hessian every fifth.
    for (Eigen::Index k = 0; k < 30; ++k) p.f(k) += 0.3 * g(rng);
    p.u.array() += 0.05;
    const bool new_h = step % 5 == 0;
    if (new_h) p.h += 0.05 * Eigen::MatrixXd::Identity(30, 30);
    ASSERT_EQ(reuse.solve(p, reuse.warm_start_from_last()), Error::kOk);
    ASSERT_EQ(fresh.solve(p, fresh.warm_start_from_last()), Error::kOk);
    EXPECT_EQ(reuse.info().factorisation_reused, step > 0 && !new_h);
    EXPECT_FALSE(fresh.info().factorisation_reused);
    EXPECT_EQ(reuse.info().status, fresh.info().status);
    EXPECT_EQ(reuse.solution().x, fresh.solution().x);  // bitwise: the kept factor is the one a refactorisation gives
    EXPECT_EQ(reuse.info().iterations, fresh.info().iterations);
  }
  // A Hessian that stops being positive definite is refactorised (and refused), not served from the kept factor.
  p.h(0, 0) = -1.0;
  EXPECT_EQ(reuse.solve(p), Error::kNotPositiveDefinite);
}

TEST(QpWarmStart, WarmStartGivesTheColdAnswer) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Index n = 2 + trial % 50;
    const Eigen::Index m = (trial * 7) % 120;
    const Problem p = testing::random_qp(rng, n, m);
    Problem next = p;  // the next control step: slightly different cost and Hessian
    for (Eigen::Index k = 0; k < n; ++k) next.f(k) += 0.2 * g(rng);
    next.h += 0.01 * Eigen::MatrixXd::Identity(n, n);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " n " << n << " m " << m);
    Solver warm;
    Solver cold;
    ASSERT_EQ(warm.setup(n, m), Error::kOk);
    ASSERT_EQ(cold.setup(n, m), Error::kOk);
    ASSERT_EQ(warm.solve(p), Error::kOk);
    ASSERT_EQ(warm.info().status, Status::kSolved);
    const Eigen::VectorXd first_x = warm.solution().x;
    // Same problem from its own solution: already optimal, no iteration.
    ASSERT_EQ(warm.solve(p, warm.warm_start_from_last()), Error::kOk);
    EXPECT_EQ(warm.info().iterations, 0);
    EXPECT_LE((warm.solution().x - first_x).lpNorm<Eigen::Infinity>(), 1e-9);
    // Next problem: active-set warm start, primal-only warm start and cold all agree.
    ASSERT_EQ(cold.solve(next), Error::kOk);
    ASSERT_EQ(warm.solve(next, warm.warm_start_from_last()), Error::kOk);
    ASSERT_EQ(warm.info().status, Status::kSolved);
    EXPECT_LE((warm.solution().x - cold.solution().x).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_LE(relative_difference(warm.info().objective, cold.info().objective), 1e-10);
    ASSERT_EQ(warm.solve(next, WarmStart{&first_x, {}, {}}), Error::kOk);
    ASSERT_EQ(warm.info().status, Status::kSolved);
    EXPECT_LE((warm.solution().x - cold.solution().x).lpNorm<Eigen::Infinity>(), 1e-8);
  }
}

TEST(QpWarmStart, WrongGuessIsRepairedAndKktHolds) {
  std::mt19937_64 rng(9);
  const Problem p = testing::random_qp(rng, 30, 60);
  std::vector<ActiveState> bounds(30, ActiveState::kUpper);
  std::vector<ActiveState> rows(60, ActiveState::kLower);
  Solver s;
  Solver cold;
  ASSERT_EQ(s.setup(30, 60), Error::kOk);
  ASSERT_EQ(cold.setup(30, 60), Error::kOk);
  ASSERT_EQ(cold.solve(p), Error::kOk);
  ASSERT_EQ(s.solve(p, WarmStart{nullptr, bounds, rows}), Error::kOk);
  EXPECT_EQ(s.info().status, Status::kSolved);
  EXPECT_LE((s.solution().x - cold.solution().x).lpNorm<Eigen::Infinity>(), 1e-8);
  // KKT signs: y <= 0 where the lower side is active, >= 0 where the upper side is.
  const Solution& sol = s.solution();
  for (Eigen::Index i = 0; i < 60; ++i) {
    if (sol.row_state[static_cast<std::size_t>(i)] == ActiveState::kLower) {
      EXPECT_LE(sol.y(i), 1e-12);
    }
    if (sol.row_state[static_cast<std::size_t>(i)] == ActiveState::kUpper) {
      EXPECT_GE(sol.y(i), -1e-12);
    }
    if (sol.row_state[static_cast<std::size_t>(i)] == ActiveState::kInactive) {
      EXPECT_EQ(sol.y(i), 0.0);
    }
  }
  const Eigen::VectorXd kkt = p.h * sol.x + p.f + p.a.transpose() * sol.y + sol.z;
  EXPECT_LE(kkt.lpNorm<Eigen::Infinity>(), 1e-9);
}

}  // namespace
}  // namespace ev4wd::qp

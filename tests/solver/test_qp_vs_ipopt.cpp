// Our solver against Ipopt (an interior point, independent code) on random strictly convex QPs of mixed sizes.
#include <gtest/gtest.h>

#include <random>

#include "ipopt_reference.hpp"
#include "qp_checks.hpp"
#include "random_qp.hpp"
#include "solver/qp.hpp"

namespace ev4wd::qp {
namespace {

using testing::objective;
using testing::relative_difference;
using testing::scaled_violation;

constexpr int kRandomProblems = 1000;
constexpr std::uint64_t kSeed = 20261212;
constexpr double kObjectiveRelTol = 1e-6;
constexpr double kViolationTol = 1e-8;

TEST(QpVersusIpopt, ThousandRandomStrictlyConvexQpsAgreeWithIpopt) {
  std::mt19937_64 rng(kSeed);
  testing::RandomSize size(2, 60, 0, 150);
  int active_total = 0;
  for (int trial = 0; trial < kRandomProblems; ++trial) {
    const auto [n, m] = size(rng);
    const Problem p = testing::random_qp(rng, n, m);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " n " << n << " m " << m);
    Solver solver;
    ASSERT_TRUE(testing::sets_up_and_solves(solver, p));
    const testing::IpoptResult ref = testing::solve_with_ipopt(p);
    ASSERT_TRUE(ref.converged) << "Ipopt status " << ref.status_code;
    ASSERT_EQ(solver.info().status, Status::kSolved);
    const Eigen::VectorXd& x = solver.solution().x;
    EXPECT_LE(relative_difference(solver.info().objective, ref.objective), kObjectiveRelTol);
    EXPECT_LE(relative_difference(objective(p, x), ref.objective), kObjectiveRelTol);
    EXPECT_LE(scaled_violation(p, x), kViolationTol);
    EXPECT_LE(solver.info().max_violation, 1e-6);
    active_total += solver.info().active_constraints;
  }
  // The family must exercise the active set, not just unconstrained minima.
  EXPECT_GT(active_total, 5 * kRandomProblems);
}

}  // namespace
}  // namespace ev4wd::qp

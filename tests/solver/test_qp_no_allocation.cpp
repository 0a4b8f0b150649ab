// solve() does no heap allocation after setup(): every allocation in this executable goes through the counting
// malloc / operator new of tests/support (malloc interposes glibc's for Eigen, which calls std::malloc directly).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "alloc_counter.hpp"
#include "random_qp.hpp"
#include "solver/qp.hpp"

namespace ev4wd::qp {
namespace {

long allocations() {
  return static_cast<long>(::ev4wd::testing::allocation_count());
}

TEST(QpNoAllocation, CountingHookSeesAllocations) {
  const long before = allocations();
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(100);  // Eigen's aligned_malloc -> malloc
  const long after_eigen = allocations();
  void* p = ::operator new(16);  // a direct call: a new-expression may be elided by the optimiser
  ::operator delete(p);
  EXPECT_GE(after_eigen - before, 1);
  EXPECT_GE(allocations() - after_eigen, 1);
  EXPECT_EQ(v.sum(), 100.0);
}

TEST(QpNoAllocation, TypicalSolvesDoNotAllocate) {
  constexpr Eigen::Index kN = 48;
  constexpr Eigen::Index kM = 100;
  std::mt19937_64 rng(1);
  const Problem first = testing::random_qp(rng, kN, kM);
  const Problem second = testing::random_qp(rng, kN, kM);
  Problem p = first;  // the caller's problem storage, updated in place below
  Solver solver;
  ASSERT_EQ(solver.setup(kN, kM), Error::kOk);
  Eigen::VectorXd shifted_x = Eigen::VectorXd::Zero(kN);
  std::vector<ActiveState> bounds(kN, ActiveState::kInactive);
  std::vector<ActiveState> rows(kM, ActiveState::kInactive);
  Problem bad = first;
  bad.h(0, 0) = -1.0;

  const long before = allocations();
  const Error e1 = solver.solve(p);  // cold
  const Status s1 = solver.info().status;
  const Error e2 = solver.solve(p, solver.warm_start_from_last());  // warm, same problem
  p.f = second.f;                                                   // next step: new data, same sizes
  p.h = second.h;
  p.a = second.a;
  const Error e3 = solver.solve(p, solver.warm_start_from_last());  // warm, new problem
  shifted_x = solver.solution().x;
  std::copy(solver.solution().bound_state.begin(), solver.solution().bound_state.end(), bounds.begin());
  std::copy(solver.solution().row_state.begin(), solver.solution().row_state.end(), rows.begin());
  p.f = first.f;
  const Error e4 = solver.solve(p, WarmStart{&shifted_x, bounds, rows});  // caller-owned warm start
  const Error e5 = solver.solve(p, WarmStart{&shifted_x, {}, {}});        // primal-only warm start
  const Error e6 = solver.solve(bad);                                     // an error path
  const long during = allocations() - before;

  EXPECT_EQ(during, 0);
  EXPECT_EQ(e1, Error::kOk);
  EXPECT_EQ(s1, Status::kSolved);
  EXPECT_EQ(e2, Error::kOk);
  EXPECT_EQ(e3, Error::kOk);
  EXPECT_EQ(e4, Error::kOk);
  EXPECT_EQ(e5, Error::kOk);
  EXPECT_EQ(e6, Error::kNotPositiveDefinite);
  EXPECT_GT(solver.info().active_constraints, 0);
}

}  // namespace
}  // namespace ev4wd::qp

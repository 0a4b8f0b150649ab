// Checks shared by the QP tests: scaled constraint violation and KKT sign conventions, and a solve that must run.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "solver/qp.hpp"
#include "solver/qp_types.hpp"

namespace ev4wd::qp::testing {

/// Max violation, rows divided by max(1, ||a_i||), bounds absolute.
inline double scaled_violation(const Problem& p, const Eigen::VectorXd& x) {
  double v = 0.0;
  for (Eigen::Index k = 0; k < x.size(); ++k) v = std::max({v, p.lb(k) - x(k), x(k) - p.ub(k)});
  const Eigen::VectorXd ax = p.a * x;
  for (Eigen::Index i = 0; i < ax.size(); ++i) {
    const double scale = std::max(1.0, p.a.row(i).norm());
    v = std::max({v, (p.l(i) - ax(i)) / scale, (ax(i) - p.u(i)) / scale});
  }
  return v;
}

inline double objective(const Problem& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.h * x) + p.f.dot(x);
}

/// Relative difference used for objectives: |a - b| / max(1, |b|).
inline double relative_difference(double a, double b) {
  return std::abs(a - b) / std::max(1.0, std::abs(b));
}

/// Sets `s` up for the size of `p` (default settings) and solves it: both calls must return Error::kOk (the status
/// of the solve is the caller's to check). Use as ASSERT_TRUE(sets_up_and_solves(s, p)).
inline ::testing::AssertionResult sets_up_and_solves(Solver& s, const Problem& p) {
  if (const Error e = s.setup(p.h.rows(), p.a.rows()); e != Error::kOk) {
    return ::testing::AssertionFailure() << "setup: " << to_string(e);
  }
  if (const Error e = s.solve(p); e != Error::kOk) {
    return ::testing::AssertionFailure() << "solve: " << to_string(e);
  }
  return ::testing::AssertionSuccess();
}

}  // namespace ev4wd::qp::testing

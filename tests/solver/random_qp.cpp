#include "random_qp.hpp"

namespace ev4wd::qp::testing {

namespace {

Eigen::MatrixXd gaussian(std::mt19937_64& rng, Eigen::Index rows, Eigen::Index cols) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index c = 0; c < cols; ++c) {
    for (Eigen::Index r = 0; r < rows; ++r) m(r, c) = g(rng);
  }
  return m;
}

}  // namespace

Problem random_qp(std::mt19937_64& rng, Eigen::Index n, Eigen::Index m, const RandomQpOptions& o) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Problem p = Problem::zeros(n, m);
  const Eigen::MatrixXd mh = gaussian(rng, n, n);
  p.h = mh * mh.transpose() / static_cast<double>(n) + 0.1 * Eigen::MatrixXd::Identity(n, n);
  p.h = 0.5 * (p.h + p.h.transpose()).eval();
  const Eigen::VectorXd x0 = gaussian(rng, n, 1);
  p.f = o.cost_scale * gaussian(rng, n, 1);
  p.a = gaussian(rng, m, n);
  const Eigen::VectorXd ax0 = p.a * x0;
  Eigen::Index equalities = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const double kind = uni(rng);
    if (kind < o.equality_fraction && equalities < n / 2) {
      p.l(i) = p.u(i) = ax0(i);
      ++equalities;
    } else if (kind < o.equality_fraction + o.free_row_fraction) {
      // free row: both sides stay infinite
    } else if (kind < 0.5) {
      p.l(i) = ax0(i) - 0.1 - 2.0 * uni(rng);
      p.u(i) = ax0(i) + 0.1 + 2.0 * uni(rng);
    } else if (kind < 0.75) {
      p.l(i) = ax0(i) - 0.1 - 2.0 * uni(rng);
    } else {
      p.u(i) = ax0(i) + 0.1 + 2.0 * uni(rng);
    }
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    const double kind = uni(rng);
    if (kind < o.bounded_var_fraction * 0.5) {
      p.lb(k) = x0(k) - 0.1 - uni(rng);
      p.ub(k) = x0(k) + 0.1 + uni(rng);
    } else if (kind < o.bounded_var_fraction * 0.75) {
      p.lb(k) = x0(k) - 0.1 - uni(rng);
    } else if (kind < o.bounded_var_fraction) {
      p.ub(k) = x0(k) + 0.1 + uni(rng);
    }
  }
  return p;
}

Problem random_infeasible_qp(std::mt19937_64& rng, Eigen::Index n, Eigen::Index m) {
  Problem p = random_qp(rng, n, m);
  std::uniform_int_distribution<int> pick(0, 2);
  const int kind = pick(rng);
  if (kind == 0 || m < 2) {
    // Box |x| <= 1 and a row sum(x) >= n + 1 that the box cannot reach.
    p.lb.setConstant(-1.0);
    p.ub.setConstant(1.0);
    p.a.row(0).setOnes();
    p.l(0) = static_cast<double>(n) + 1.0;
    p.u(0) = kInf;
  } else if (kind == 1) {
    // Two parallel rows with disjoint ranges: a'x >= 1 and 2 a'x <= 1.
    p.a.row(1) = 2.0 * p.a.row(0);
    p.l(0) = 1.0;
    p.u(0) = kInf;
    p.l(1) = -kInf;
    p.u(1) = 1.0;
  } else {
    // Two equalities on the same row with different right-hand sides.
    p.a.row(1) = p.a.row(0);
    p.l(0) = p.u(0) = 0.5;
    p.l(1) = p.u(1) = 1.5;
  }
  return p;
}

}  // namespace ev4wd::qp::testing

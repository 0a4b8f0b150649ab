// Random strictly convex QPs with a known feasible point, for the tests and the benchmark (fixed seeds).
#pragma once

#include <random>
#include <utility>

#include "solver/qp_types.hpp"

namespace ev4wd::qp::testing {

struct RandomQpOptions {
  double equality_fraction = 0.1;   ///< of the rows (at most n / 2 equalities in total)
  double free_row_fraction = 0.05;  ///< rows with both sides infinite
  double bounded_var_fraction = 0.6;
  double cost_scale = 5.0;  ///< |f| large enough that many constraints are active
};

/// Sizes of random problems: n variables and m rows, each uniform on its closed range (n drawn first).
class RandomSize {
 public:
  RandomSize(Eigen::Index n_min, Eigen::Index n_max, Eigen::Index m_min, Eigen::Index m_max)
      : n_(n_min, n_max), m_(m_min, m_max) {}
  std::pair<Eigen::Index, Eigen::Index> operator()(std::mt19937_64& rng) {
    const Eigen::Index n = n_(rng);
    return {n, m_(rng)};
  }

 private:
  std::uniform_int_distribution<Eigen::Index> n_;
  std::uniform_int_distribution<Eigen::Index> m_;
};

/// H = M M' / n + 0.1 I, x0 ~ N(0, 1) strictly feasible for the inequalities; rows are two-sided, one-sided,
/// equalities or free; variables have two-sided, one-sided or no bounds.
Problem random_qp(std::mt19937_64& rng, Eigen::Index n, Eigen::Index m, const RandomQpOptions& options = {});

/// A problem whose constraints contradict each other (box |x| <= 1 and a row sum(x) >= n + 1, parallel rows with
/// disjoint ranges, or two different equalities on one row). Needs m >= 1.
Problem random_infeasible_qp(std::mt19937_64& rng, Eigen::Index n, Eigen::Index m);

}  // namespace ev4wd::qp::testing

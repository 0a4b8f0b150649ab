// Independent reference solutions for the QP tests and benchmark: the same QP as a small Ipopt TNLP with exact
// derivatives (interior point; nothing shared with the active-set solver but the Problem struct).
#pragma once

#include <Eigen/Core>

#include "solver/qp_types.hpp"

namespace ev4wd::qp::testing {

struct IpoptResult {
  bool converged = false;   ///< Ipopt returned Solve_Succeeded (or Solved_To_Acceptable_Level)
  bool infeasible = false;  ///< Ipopt returned Infeasible_Problem_Detected
  Eigen::VectorXd x;
  double objective = 0.0;
  int status_code = 0;  ///< Ipopt's ApplicationReturnStatus
};

/// Solves the QP with Ipopt (tol 1e-10, adaptive mu, print_level 0, no bound relaxation).
IpoptResult solve_with_ipopt(const Problem& problem, double tol = 1e-10);

}  // namespace ev4wd::qp::testing

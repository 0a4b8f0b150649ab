#include "solver/qp_types.hpp"

#include <cmath>

namespace ev4wd::qp {

Problem Problem::zeros(Eigen::Index n, Eigen::Index m) {
  Problem p;
  p.h = Eigen::MatrixXd::Identity(n, n);
  p.f = Eigen::VectorXd::Zero(n);
  p.a = Eigen::MatrixXd::Zero(m, n);
  p.l = Eigen::VectorXd::Constant(m, -kInf);
  p.u = Eigen::VectorXd::Constant(m, kInf);
  p.lb = Eigen::VectorXd::Constant(n, -kInf);
  p.ub = Eigen::VectorXd::Constant(n, kInf);
  return p;
}

std::string_view to_string(Error error) {
  switch (error) {
    case Error::kOk:
      return "ok";
    case Error::kInvalidSettings:
      return "invalid_settings";
    case Error::kInvalidDimension:
      return "invalid_dimension";
    case Error::kNotSetUp:
      return "not_set_up";
    case Error::kDimensionMismatch:
      return "dimension_mismatch";
    case Error::kNonFiniteData:
      return "non_finite_data";
    case Error::kInvalidBounds:
      return "invalid_bounds";
    case Error::kNotSymmetric:
      return "not_symmetric";
    case Error::kNotPositiveDefinite:
      return "not_positive_definite";
  }
  return "unknown";
}

std::string_view to_string(Status status) {
  switch (status) {
    case Status::kSolved:
      return "solved";
    case Status::kInaccurate:
      return "inaccurate";
    case Status::kInfeasible:
      return "infeasible";
    case Status::kMaxIterations:
      return "max_iterations";
    case Status::kTimeLimit:
      return "time_limit";
  }
  return "unknown";
}

bool status_from_string(std::string_view text, Status* status) {
  for (Status s :
       {Status::kSolved, Status::kInaccurate, Status::kInfeasible, Status::kMaxIterations, Status::kTimeLimit}) {
    if (to_string(s) == text) {
      *status = s;
      return true;
    }
  }
  return false;
}

Error validate(const Settings& s) {
  const bool ok = s.max_iterations > 0 && s.tol_primal > 0.0 && std::isfinite(s.tol_primal) && s.tol_dual > 0.0 &&
                  std::isfinite(s.tol_dual) && s.tol_rank > 0.0 && s.tol_rank < 1.0 && s.tol_pd > 0.0 &&
                  s.tol_pd < 1.0 && s.tol_symmetry >= 0.0 && std::isfinite(s.tol_symmetry) &&
                  s.warm_start_active_tol >= 0.0 && std::isfinite(s.warm_start_active_tol) && s.max_time_us >= 0.0 &&
                  std::isfinite(s.max_time_us);
  return ok ? Error::kOk : Error::kInvalidSettings;
}

}  // namespace ev4wd::qp

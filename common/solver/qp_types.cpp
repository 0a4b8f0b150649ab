#include "solver/qp_types.hpp"

#include <array>
#include <cmath>
#include <optional>

#include "core/names.hpp"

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

namespace {

constexpr std::array<NamedValue<Error>, 9> kErrors{{{Error::kOk, "ok"},
                                                    {Error::kInvalidSettings, "invalid_settings"},
                                                    {Error::kInvalidDimension, "invalid_dimension"},
                                                    {Error::kNotSetUp, "not_set_up"},
                                                    {Error::kDimensionMismatch, "dimension_mismatch"},
                                                    {Error::kNonFiniteData, "non_finite_data"},
                                                    {Error::kInvalidBounds, "invalid_bounds"},
                                                    {Error::kNotSymmetric, "not_symmetric"},
                                                    {Error::kNotPositiveDefinite, "not_positive_definite"}}};
constexpr std::array<NamedValue<Status>, 5> kStatuses{{{Status::kSolved, "solved"},
                                                       {Status::kInaccurate, "inaccurate"},
                                                       {Status::kInfeasible, "infeasible"},
                                                       {Status::kMaxIterations, "max_iterations"},
                                                       {Status::kTimeLimit, "time_limit"}}};

}  // namespace

std::string_view to_string(Error error) {
  return name_of(kErrors, error, "unknown");
}

std::string_view to_string(Status status) {
  return name_of(kStatuses, status, "unknown");
}

bool status_from_string(std::string_view text, Status* status) {
  const std::optional<Status> s = parse_name(kStatuses, text);
  if (s) {
    *status = *s;
  }
  return s.has_value();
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

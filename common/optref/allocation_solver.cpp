#include "optref/allocation_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <regex>
#include <stdexcept>
#include <utility>

#include <Eigen/LU>

#include "core/names.hpp"
#include "effectiveness/eq7.hpp"
#include "solver/ipopt_headers.hpp"

namespace ev4wd::optref {

namespace {

constexpr std::array<NamedValue<SolveStatus>, 5> kSolveStatuses{{{SolveStatus::optimal, "optimal"},
                                                                 {SolveStatus::acceptable, "acceptable"},
                                                                 {SolveStatus::infeasible, "infeasible"},
                                                                 {SolveStatus::iteration_limit, "iteration_limit"},
                                                                 {SolveStatus::failed, "failed"}}};

}  // namespace

std::string_view to_string(SolveStatus s) {
  return name_of(kSolveStatuses, s, "failed");
}

std::optional<SolveStatus> solve_status_from_string(std::string_view s) {
  return parse_name(kSolveStatuses, s);
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr Number kInf = 1e19;             // Ipopt's default nlp_upper_bound_inf
constexpr Number kObjectiveScale = 1e-3;  // W -> kW for Ipopt

constexpr Index kRowFx = 0;
constexpr Index kRowMz = 1;
constexpr Index kRowCurrent = 2;    // + j
constexpr Index kRowVoltage = 6;    // + j
constexpr Index kRowFriction = 10;  // + j
// The power rows follow: 14 + j with the friction rows, 10 + j without (AllocationTnlp::row_power).
constexpr Index kN = static_cast<Index>(2 * kWheels);
constexpr Index kW = static_cast<Index>(kWheels);

Eigen::Vector2d motor_x(const Number* x, std::size_t j) {
  return Eigen::Vector2d(x[2 * j], x[2 * j + 1]);
}

/// The TNLP for one operating point. Constraint rows as in allocation_solver.hpp.
class AllocationTnlp final : public Ipopt::TNLP {
 public:
  AllocationTnlp(const AllocationProblem& problem, const Currents& start) : p_(problem), start_(start) {}

  /// New data with the same structure (same friction and power flags), for IpoptApplication::ReOptimizeTNLP.
  void reset(const AllocationProblem& problem, const Currents& start) {
    p_ = problem;
    start_ = start;
    have_x_ = false;
  }
  [[nodiscard]] bool same_structure(const AllocationProblem& problem) const {
    return p_.friction_limit == problem.friction_limit && p_.power_limit == problem.power_limit;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = kN;
    m = rows();
    nnz_jac_g = 2 * kN + 2 * kN + (p_.friction_limit ? kN : 0) + (p_.power_limit ? kN : 0);
    nnz_h_lag = 3 * kW;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -kInf;
      x_u[i] = kInf;
    }
    g_l[kRowFx] = g_u[kRowFx] = p_.total_torque_demand_nm();
    g_l[kRowMz] = g_u[kRowMz] = p_.yaw_torque_demand_nm();
    for (Index j = 0; j < kW; ++j) {
      g_l[kRowCurrent + j] = -kInf;
      g_u[kRowCurrent + j] = 1.0;
      g_l[kRowVoltage + j] = -kInf;
      g_u[kRowVoltage + j] = 1.0;
      if (p_.friction_limit) {
        g_l[kRowFriction + j] = -p_.friction_torque_nm[static_cast<std::size_t>(j)];
        g_u[kRowFriction + j] = p_.friction_torque_nm[static_cast<std::size_t>(j)];
      }
      if (p_.power_limit) {
        // A motor without a limit (or at standstill) keeps its row, free: the structure stays per problem.
        const bool limited = p_.motors[static_cast<std::size_t>(j)].has_power_limit();
        g_l[row_power(j)] = limited ? -1.0 : -kInf;
        g_u[row_power(j)] = limited ? 1.0 : kInf;
      }
    }
    return m == rows();
  }

  bool get_scaling_parameters(Number& obj_scaling, bool& use_x_scaling, Index /*n*/, Number* /*x_scaling*/,
                              bool& use_g_scaling, Index m, Number* g_scaling) override {
    obj_scaling = kObjectiveScale;
    use_x_scaling = false;
    use_g_scaling = true;
    // Torque rows in units of one motor's rated torque, the ratio rows as they are.
    const double t_ref = p_.motors[0].kt_nm_a * p_.motors[0].i_max_a;
    for (Index i = 0; i < m; ++i) {
      g_scaling[i] = 1.0;
    }
    g_scaling[kRowFx] = g_scaling[kRowMz] = 1.0 / t_ref;
    if (p_.friction_limit) {
      for (Index j = 0; j < kW; ++j) {
        g_scaling[kRowFriction + j] = 1.0 / t_ref;
      }
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool /*init_z*/, Number* /*z_L*/, Number* /*z_U*/,
                          Index /*m*/, bool /*init_lambda*/, Number* /*lambda*/) override {
    if (init_x) {
      for (Index i = 0; i < n; ++i) {
        x[i] = start_(i);
      }
    }
    return true;
  }

  bool eval_f(Index /*n*/, const Number* x, bool /*new_x*/, Number& obj_value) override {
    obj_value = 0.0;
    for (std::size_t j = 0; j < kWheels; ++j) {
      obj_value += p_.motors[j].total_power_w(motor_x(x, j));
    }
    return true;
  }

  bool eval_grad_f(Index /*n*/, const Number* x, bool /*new_x*/, Number* grad_f) override {
    for (std::size_t j = 0; j < kWheels; ++j) {
      const Eigen::Vector2d g = p_.motors[j].total_power_gradient(motor_x(x, j));
      grad_f[2 * j] = g(0);
      grad_f[2 * j + 1] = g(1);
    }
    return true;
  }

  bool eval_g(Index /*n*/, const Number* x, bool /*new_x*/, Index /*m*/, Number* g) override {
    g[kRowFx] = 0.0;
    g[kRowMz] = 0.0;
    for (std::size_t j = 0; j < kWheels; ++j) {
      const MotorSteadyState& mo = p_.motors[j];
      const Eigen::Vector2d xj = motor_x(x, j);
      const double t = mo.torque_nm(xj);
      const Index jj = static_cast<Index>(j);
      g[kRowFx] += t;
      g[kRowMz] += kYawSign[j] * t;
      g[kRowCurrent + jj] = mo.current_ratio2(xj);
      g[kRowVoltage + jj] = mo.voltage_ratio2(xj);
      if (p_.friction_limit) {
        g[kRowFriction + jj] = t;
      }
      if (p_.power_limit) {
        g[row_power(jj)] = mo.power_ratio(xj);
      }
    }
    return true;
  }

  bool eval_jac_g(Index /*n*/, const Number* x, bool /*new_x*/, Index /*m*/, Index nele_jac, Index* i_row, Index* j_col,
                  Number* values) override {
    Index k = 0;
    if (values == nullptr) {
      for (const Index row : {kRowFx, kRowMz}) {
        for (Index c = 0; c < kN; ++c, ++k) {
          i_row[k] = row;
          j_col[k] = c;
        }
      }
      for (Index j = 0; j < kW; ++j) {
        for (const Index row : {kRowCurrent + j, kRowVoltage + j}) {
          for (Index c = 2 * j; c < 2 * j + 2; ++c, ++k) {
            i_row[k] = row;
            j_col[k] = c;
          }
        }
      }
      if (p_.friction_limit) {
        for (Index j = 0; j < kW; ++j) {
          for (Index c = 2 * j; c < 2 * j + 2; ++c, ++k) {
            i_row[k] = kRowFriction + j;
            j_col[k] = c;
          }
        }
      }
      if (p_.power_limit) {
        for (Index j = 0; j < kW; ++j) {
          for (Index c = 2 * j; c < 2 * j + 2; ++c, ++k) {
            i_row[k] = row_power(j);
            j_col[k] = c;
          }
        }
      }
      return k == nele_jac;
    }
    // Rows Fx and Mz: the torque gradients, the Mz row with the signs of eq. 7.
    for (std::size_t j = 0; j < kWheels; ++j) {
      const Eigen::Vector2d gt = p_.motors[j].torque_gradient(motor_x(x, j));
      values[2 * j] = gt(0);
      values[2 * j + 1] = gt(1);
      values[kN + 2 * j] = kYawSign[j] * gt(0);
      values[kN + 2 * j + 1] = kYawSign[j] * gt(1);
    }
    k = 2 * kN;
    for (std::size_t j = 0; j < kWheels; ++j) {
      const MotorSteadyState& mo = p_.motors[j];
      const Eigen::Vector2d xj = motor_x(x, j);
      const Eigen::Vector2d gi = mo.current_ratio2_gradient(xj);
      const Eigen::Vector2d gu = mo.voltage_ratio2_gradient(xj);
      values[k++] = gi(0);
      values[k++] = gi(1);
      values[k++] = gu(0);
      values[k++] = gu(1);
    }
    if (p_.friction_limit) {
      for (std::size_t j = 0; j < kWheels; ++j) {
        const Eigen::Vector2d gt = p_.motors[j].torque_gradient(motor_x(x, j));
        values[k++] = gt(0);
        values[k++] = gt(1);
      }
    }
    if (p_.power_limit) {
      for (std::size_t j = 0; j < kWheels; ++j) {
        const Eigen::Vector2d gp = p_.motors[j].power_ratio_gradient(motor_x(x, j));
        values[k++] = gp(0);
        values[k++] = gp(1);
      }
    }
    return k == nele_jac;
  }

  bool eval_h(Index /*n*/, const Number* x, bool /*new_x*/, Number obj_factor, Index /*m*/, const Number* lambda,
              bool /*new_lambda*/, Index nele_hess, Index* i_row, Index* j_col, Number* values) override {
    // The Lagrangian is separable by motor: one 2x2 block per wheel, lower triangle (0,0), (1,0), (1,1).
    if (values == nullptr) {
      for (Index j = 0; j < kW; ++j) {
        i_row[3 * j] = 2 * j;
        j_col[3 * j] = 2 * j;
        i_row[3 * j + 1] = 2 * j + 1;
        j_col[3 * j + 1] = 2 * j;
        i_row[3 * j + 2] = 2 * j + 1;
        j_col[3 * j + 2] = 2 * j + 1;
      }
      return nele_hess == 3 * kW;
    }
    for (std::size_t j = 0; j < kWheels; ++j) {
      const MotorSteadyState& mo = p_.motors[j];
      const Index jj = static_cast<Index>(j);
      double torque_weight = lambda[kRowFx] + kYawSign[j] * lambda[kRowMz];
      if (p_.friction_limit) {
        torque_weight += lambda[kRowFriction + jj];
      }
      Eigen::Matrix2d h = obj_factor * mo.total_power_hessian(motor_x(x, j)) + torque_weight * mo.torque_hessian() +
                          lambda[kRowCurrent + jj] * mo.current_ratio2_hessian() +
                          lambda[kRowVoltage + jj] * mo.voltage_ratio2_hessian();
      if (p_.power_limit) {
        h += lambda[row_power(jj)] * mo.power_ratio_hessian();
      }
      values[3 * j] = h(0, 0);
      values[3 * j + 1] = h(1, 0);
      values[3 * j + 2] = h(1, 1);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn /*status*/, Index n, const Number* x, const Number* /*z_L*/,
                         const Number* /*z_U*/, Index /*m*/, const Number* /*g*/, const Number* /*lambda*/,
                         Number /*obj_value*/, const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    have_x_ = true;
    for (Index i = 0; i < n; ++i) {
      x_(i) = std::isfinite(x[i]) ? x[i] : 0.0;
    }
  }

  [[nodiscard]] bool have_solution() const { return have_x_; }
  [[nodiscard]] const Currents& solution() const { return x_; }

 private:
  [[nodiscard]] Index row_power(Index j) const { return (p_.friction_limit ? kRowFriction + kW : kRowFriction) + j; }
  [[nodiscard]] Index rows() const { return row_power(0) + (p_.power_limit ? kW : 0); }

  AllocationProblem p_;
  Currents start_;
  Currents x_ = Currents::Zero();
  bool have_x_ = false;
};

/// Collects what Ipopt prints (used for the derivative checker's report).
class CaptureJournal final : public Ipopt::Journal {
 public:
  CaptureJournal() : Ipopt::Journal("ev4wd-optref-capture", Ipopt::J_ITERSUMMARY) {}
  [[nodiscard]] const std::string& text() const { return text_; }

 protected:
  void PrintImpl(Ipopt::EJournalCategory /*category*/, Ipopt::EJournalLevel /*level*/, const char* str) override {
    text_ += str;
  }
  void PrintfImpl(Ipopt::EJournalCategory /*category*/, Ipopt::EJournalLevel /*level*/, const char* pformat,
                  va_list ap) override {
    va_list copy;
    va_copy(copy, ap);
    const int len = std::vsnprintf(nullptr, 0, pformat, copy);
    va_end(copy);
    if (len > 0) {
      std::string buf(static_cast<std::size_t>(len) + 1, '\0');
      std::vsnprintf(buf.data(), buf.size(), pformat, ap);
      buf.resize(static_cast<std::size_t>(len));
      text_ += buf;
    }
  }
  void FlushBufferImpl() override {}

 private:
  std::string text_;
};

void validate(const SolverSettings& s) {
  if (!(s.tol > 0.0) || !(s.acceptable_tol >= s.tol) || !(s.constr_viol_tol > 0.0) || s.max_iter < 0 ||
      s.print_level < 0 || s.print_level > 12) {
    throw std::invalid_argument("optref: invalid SolverSettings (tol > 0, acceptable_tol >= tol, max_iter >= 0)");
  }
}

Ipopt::SmartPtr<Ipopt::IpoptApplication> make_application(const SolverSettings& s) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetStringValue("sb", "yes");  // no banner
  o.SetIntegerValue("print_level", s.print_level);
  o.SetNumericValue("tol", s.tol);
  o.SetNumericValue("acceptable_tol", s.acceptable_tol);
  o.SetNumericValue("constr_viol_tol", s.constr_viol_tol);
  o.SetIntegerValue("max_iter", s.max_iter);
  o.SetStringValue("hessian_approximation", "exact");
  o.SetStringValue("mu_strategy", s.mu_strategy);
  o.SetStringValue("linear_solver", s.linear_solver);
  o.SetStringValue("nlp_scaling_method", "user-scaling");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    throw std::runtime_error("optref: Ipopt failed to initialise (options?)");
  }
  return app;
}

SolveStatus classify(Ipopt::ApplicationReturnStatus st) {
  switch (st) {
    case Ipopt::Solve_Succeeded:
      return SolveStatus::optimal;
    case Ipopt::Solved_To_Acceptable_Level:
      return SolveStatus::acceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return SolveStatus::infeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolveStatus::iteration_limit;
    default:
      return SolveStatus::failed;
  }
}

}  // namespace

struct AllocationSolver::Impl {
  SolverSettings settings;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  /// The TNLP of the previous solve: reused with ReOptimizeTNLP while the structure (the friction and power rows)
  /// is the same, which saves Ipopt's per-solve setup (most of the time of an 8-variable solve).
  Ipopt::SmartPtr<AllocationTnlp> tnlp;
};

AllocationSolver::AllocationSolver(const SolverSettings& settings) : impl_(std::make_unique<Impl>()) {
  validate(settings);
  impl_->settings = settings;
  impl_->app = make_application(settings);
}

AllocationSolver::~AllocationSolver() = default;

const SolverSettings& AllocationSolver::settings() const {
  return impl_->settings;
}

AllocationSolution evaluate_allocation(const AllocationProblem& problem, const Currents& x, SolveStatus status,
                                       int ipopt_status, int iterations) {
  AllocationSolution s;
  s.status = status;
  s.ipopt_status = ipopt_status;
  s.iterations = iterations;
  s.x = x;
  double sum_t = 0.0;
  double sum_yaw = 0.0;
  for (std::size_t j = 0; j < kWheels; ++j) {
    const MotorSteadyState& m = problem.motors[j];
    const Eigen::Vector2d xj = AllocationProblem::motor_x(x, j);
    s.i_dt_a[j] = xj(0);
    s.i_qt_a[j] = xj(1);
    s.torque_nm[j] = m.torque_nm(xj);
    s.power_w += m.total_power_w(xj);
    s.inverter_w += m.inverter_loss_w(xj);
    s.slip_w += m.slip_power_w(xj);
    sum_t += s.torque_nm[j];
    sum_yaw += kYawSign[j] * s.torque_nm[j];
    s.max_current_ratio = std::max(s.max_current_ratio, std::sqrt(m.current_ratio2(xj)));
    s.max_voltage_ratio = std::max(s.max_voltage_ratio, std::sqrt(m.voltage_ratio2(xj)));
    s.max_power_ratio = std::max(s.max_power_ratio, std::abs(m.power_ratio(xj)));
  }
  s.unallocated_fx_n = problem.demand.fx_n - sum_t / problem.wheel_radius_m;
  s.unallocated_mz_nm = problem.demand.mz_nm - eq7_yaw_arm(problem.wheel_radius_m, problem.track_m) * sum_yaw;
  return s;
}

bool demand_exceeds_torque_capacity(const AllocationProblem& problem) {
  constexpr double kUnbounded = std::numeric_limits<double>::infinity();
  std::array<double, kWheels> lo{};
  std::array<double, kWheels> hi{};
  // What the relative margin below is taken of: the finite ends of each pair's range.
  const auto finite_abs = [](double v) { return std::isfinite(v) ? std::abs(v) : 0.0; };
  for (std::size_t j = 0; j < kWheels; ++j) {
    const MotorSteadyState& m = problem.motors[j];
    lo[j] = -kUnbounded;
    hi[j] = kUnbounded;
    if (m.kr_nm_a2 == 0.0) {
      // x = A_i^-1 (i - b_i) over |i| <= i_max: i_qt ranges over c +- r with c = -e2' A_i^-1 b_i,
      // r = i_max |A_i^-T e2|.
      const Eigen::Matrix2d inv = m.a_i.inverse();
      const double c = -(inv.row(1).dot(m.b_i));
      const double r = m.i_max_a * inv.row(1).norm();
      lo[j] = m.kt_nm_a * (c - r);
      hi[j] = m.kt_nm_a * (c + r);
    }
    if (problem.friction_limit) {
      lo[j] = std::max(lo[j], -problem.friction_torque_nm[j]);
      hi[j] = std::min(hi[j], problem.friction_torque_nm[j]);
    }
    if (m.has_power_limit()) {
      lo[j] = std::max(lo[j], -m.power_limited_torque_nm());
      hi[j] = std::min(hi[j], m.power_limited_torque_nm());
    }
  }
  // Relative margin so that demands exactly at the capacity are left to Ipopt.
  const auto outside = [&finite_abs](double v, double a, double b) {
    const double margin = 1e-6 * (finite_abs(a) + finite_abs(b));
    return v < a - margin || v > b + margin;
  };
  const double left = 0.5 * (problem.total_torque_demand_nm() - problem.yaw_torque_demand_nm());
  const double right = 0.5 * (problem.total_torque_demand_nm() + problem.yaw_torque_demand_nm());
  return outside(left, lo[0] + lo[2], hi[0] + hi[2]) || outside(right, lo[1] + lo[3], hi[1] + hi[3]);
}

AllocationSolution AllocationSolver::solve(const AllocationProblem& problem, const std::optional<Currents>& start) {
  const Currents x0 = start.value_or(equal_split_currents(problem));
  if (demand_exceeds_torque_capacity(problem)) {
    return evaluate_allocation(problem, equal_split_currents(problem), SolveStatus::infeasible, kIpoptNotRun, 0);
  }
  Ipopt::SmartPtr<AllocationTnlp>& tnlp = impl_->tnlp;
  Ipopt::ApplicationReturnStatus st;
  if (Ipopt::IsValid(tnlp) && tnlp->same_structure(problem)) {
    tnlp->reset(problem, x0);
    st = impl_->app->ReOptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  } else {
    tnlp = new AllocationTnlp(problem, x0);
    st = impl_->app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  }
  int iterations = 0;
  if (Ipopt::IsValid(impl_->app->Statistics())) {
    iterations = impl_->app->Statistics()->IterationCount();
  }
  const Currents x = tnlp->have_solution() ? tnlp->solution() : x0;
  return evaluate_allocation(problem, x, classify(st), static_cast<int>(st), iterations);
}

DerivativeCheckReport AllocationSolver::check_derivatives(const AllocationProblem& problem, const Currents& at,
                                                          double tolerance) {
  SolverSettings s = impl_->settings;
  s.max_iter = 0;
  s.print_level = 0;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = make_application(s);
  app->Options()->SetStringValue("derivative_test", "second-order");
  app->Options()->SetNumericValue("derivative_test_tol", tolerance);
  // Forward differences with step h = perturbation * max(1, |x_i|): their rounding error is about eps |g| / h. Ipopt
  // 3.14.17 (Debian 13) measures an entry's error relative to |finite difference| (3.11.9, Debian 12: to
  // max(|finite difference|, 1)), so a small true entry of a large row (the reluctance torque's d(Fx)/d(i_d) of
  // about 1e-4 in a row of order 1e2 N) showed a 1.5e-3 error at Ipopt's default 1e-8: rounding, not a wrong
  // derivative. At 1e-6 rounding is 1e-2 of that, and truncation (|g''| h / 2 for these smooth rows) stays far below
  // the tolerance; a wrong derivative is off by order 1 at any step.
  app->Options()->SetNumericValue("derivative_test_perturbation", 1e-6);
  app->Options()->SetStringValue("derivative_test_print_all", "no");
  Ipopt::SmartPtr<CaptureJournal> journal = new CaptureJournal();
  app->Jnlst()->AddJournal(Ipopt::SmartPtr<Ipopt::Journal>(GetRawPtr(journal)));
  Ipopt::SmartPtr<AllocationTnlp> tnlp = new AllocationTnlp(problem, at);
  (void)app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));

  DerivativeCheckReport r;
  r.output = journal->text();
  const bool started = r.output.find("Starting derivative checker for second derivatives") != std::string::npos;
  const bool clean = r.output.find("No errors detected by derivative checker") != std::string::npos;
  std::smatch m;
  const std::regex errors_re("Derivative checker detected ([0-9]+) error");
  if (std::regex_search(r.output, m, errors_re)) {
    r.errors = std::stoi(m[1].str());
    r.ran = started;
  } else {
    r.ran = started && clean;
  }
  return r;
}

}  // namespace ev4wd::optref

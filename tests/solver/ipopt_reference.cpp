#include "ipopt_reference.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>

namespace ev4wd::qp::testing {

namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr double kIpoptInf = 1e20;  // Ipopt's default nlp_{lower,upper}_bound_inf is +-1e19

double clip(double v) {
  return std::clamp(v, -kIpoptInf, kIpoptInf);
}

class QpTnlp : public Ipopt::TNLP {
 public:
  QpTnlp(const Problem& p, IpoptResult* out) : p_(p), out_(out) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = static_cast<Index>(p_.h.rows());
    m = static_cast<Index>(p_.a.rows());
    nnz_jac_g = n * m;
    nnz_h_lag = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = clip(p_.lb(i));
      x_u[i] = clip(p_.ub(i));
    }
    for (Index i = 0; i < m; ++i) {
      g_l[i] = clip(p_.l(i));
      g_u[i] = clip(p_.u(i));
    }
    return true;
  }

  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = 0.0;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    obj = 0.5 * xv.dot(p_.h * xv) + p_.f.dot(xv);
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::Map<Eigen::VectorXd>(grad, n) = p_.h * xv + p_.f;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::Map<Eigen::VectorXd>(g, m) = p_.a * xv;
    return true;
  }

  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* row, Index* col, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < m; ++r) {
      for (Index c = 0; c < n; ++c, ++k) {
        if (values == nullptr) {
          row[k] = r;
          col[k] = c;
        } else {
          values[k] = p_.a(r, c);
        }
      }
    }
    return true;
  }

  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* row,
              Index* col, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < n; ++r) {
      for (Index c = 0; c <= r; ++c, ++k) {
        if (values == nullptr) {
          row[k] = r;
          col[k] = c;
        } else {
          values[k] = obj_factor * p_.h(r, c);
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    out_->x = Eigen::Map<const Eigen::VectorXd>(x, n);
    out_->objective = obj;
  }

 private:
  const Problem& p_;
  IpoptResult* out_;
};

}  // namespace

IpoptResult solve_with_ipopt(const Problem& problem, double tol) {
  IpoptResult result;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", tol);
  app->Options()->SetNumericValue("constr_viol_tol", tol);
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  app->Options()->SetIntegerValue("max_iter", 3000);
  if (app->Initialize() != Ipopt::Solve_Succeeded) return result;
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new QpTnlp(problem, &result);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
  result.status_code = static_cast<int>(status);
  result.converged = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  result.infeasible = status == Ipopt::Infeasible_Problem_Detected;
  return result;
}

}  // namespace ev4wd::qp::testing

#include "alloc/mpca_slip_reference.hpp"

#include <cmath>

#include "solver/barrier.hpp"
#include "solver/ipopt_headers.hpp"

namespace ev4wd {
namespace {

using Ipopt::Index;
using Ipopt::Number;
using X = MpcaSlipProblem::X;
using U = MpcaSlipProblem::U;
using Stacked = MpcaCgmres::Stacked;
constexpr int kDim = MpcaCgmres::kDim;

class MpcaTnlp final : public Ipopt::TNLP {
 public:
  MpcaTnlp(const MpcaCgmres& solver, double t, const X& x0, const Stacked& start)
      : s_(solver), t_(t), x0_(x0), start_(start), result_(start) {
    dtau_ = s_.horizon_at(t) / kMpcaHorizonSteps;
  }
  [[nodiscard]] const Stacked& result() const { return result_; }
  [[nodiscard]] bool result_valid() const { return result_valid_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = kDim;
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = kDim * (kDim + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index, Number*, Number*) override {
    const MpcaSlipBounds& b = s_.problem().bounds();
    for (Index i = 0; i < n; ++i) {
      x_l[i] = b.ut_min_nm[i % 2];
      x_u[i] = b.ut_max_nm[i % 2];
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (init_x) {
      for (Index i = 0; i < n; ++i) x[i] = start_[i];
    }
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& obj) override {
    const Stacked u = Eigen::Map<const Stacked>(x);
    const MpcaSlipProblem& p = s_.problem();
    X xi = x0_;
    double j = 0.0;
    for (int i = 0; i < kMpcaHorizonSteps; ++i) {
      const U ui = u.segment<2>(2 * i);
      j += p.stage_cost(xi, ui) * dtau_;
      xi = s_.prediction_step(t_ + i * dtau_, xi, ui, dtau_);  // the same discrete prediction as C/GMRES
    }
    obj = j;
    return std::isfinite(j);
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* grad) override {
    Stacked g;
    s_.optimality_residual(t_, x0_, Eigen::Map<const Stacked>(x), g);
    g *= dtau_;
    for (int i = 0; i < kDim; ++i) grad[i] = g[i];
    return g.allFinite();
  }
  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override { return true; }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index, Index* irow,
              Index* jcol, Number* values) override {
    if (values == nullptr) {
      Index k = 0;
      for (Index i = 0; i < kDim; ++i) {
        for (Index j = 0; j <= i; ++j, ++k) {
          irow[k] = i;
          jcol[k] = j;
        }
      }
      return true;
    }
    const Stacked u = Eigen::Map<const Stacked>(x);
    Eigen::Matrix<double, kDim, kDim> h;
    Stacked g0;
    smooth_gradient(u, g0);
    const MpcaSlipBounds& b = s_.problem().bounds();
    for (int j = 0; j < kDim; ++j) {
      const double lo = b.ut_min_nm[j % 2];
      const double hi = b.ut_max_nm[j % 2];
      const double room = std::min(u[j] - lo, hi - u[j]);
      double step = std::min(1.0e-6 * std::max(1.0, std::abs(u[j])), 0.5 * room);
      const double dir = (hi - u[j] >= u[j] - lo) ? 1.0 : -1.0;  // probe towards the farther bound
      Stacked up = u;
      up[j] += dir * step;
      Stacked g1;
      smooth_gradient(up, g1);
      h.col(j) = (g1 - g0) / (dir * step);
    }
    h = 0.5 * (h + h.transpose()).eval();
    for (int j = 0; j < kDim; ++j) {
      h(j, j) +=
          quadratic_box_barrier(u[j], b.ut_min_nm[j % 2], b.ut_max_nm[j % 2], s_.problem().params().rho).hessian *
          dtau_;
    }
    Index k = 0;
    for (Index i = 0; i < kDim; ++i) {
      for (Index j = 0; j <= i; ++j, ++k) values[k] = obj_factor * h(i, j);
    }
    return h.allFinite();
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    Stacked u;
    for (Index i = 0; i < n; ++i) u[i] = x[i];
    bool ok = u.allFinite();
    for (int i = 0; i < kMpcaHorizonSteps && ok; ++i) ok = s_.problem().strictly_feasible(U(u.segment<2>(2 * i)));
    result_valid_ = ok;
    if (ok) result_ = u;
  }

 private:
  /// Gradient without the barrier term (the barrier's Hessian is added analytically).
  void smooth_gradient(const Stacked& u, Stacked& g) const {
    s_.optimality_residual(t_, x0_, u, g);
    const MpcaSlipBounds& b = s_.problem().bounds();
    const double rho = s_.problem().params().rho;
    for (int j = 0; j < kDim; ++j) {
      g[j] -= quadratic_box_barrier(u[j], b.ut_min_nm[j % 2], b.ut_max_nm[j % 2], rho).gradient;
    }
    g *= dtau_;
  }

  const MpcaCgmres& s_;
  double t_;
  X x0_;
  Stacked start_;
  Stacked result_;
  bool result_valid_ = false;
  double dtau_ = 0.0;
};

}  // namespace

struct MpcaIpoptReference::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
};

MpcaIpoptReference::MpcaIpoptReference() : impl_(std::make_unique<Impl>()) {
  impl_->app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *impl_->app->Options();
  o.SetStringValue("sb", "yes");
  o.SetIntegerValue("print_level", 0);
  o.SetNumericValue("tol", 1.0e-10);
  o.SetNumericValue("acceptable_tol", 1.0e-7);
  o.SetIntegerValue("max_iter", 300);
  o.SetNumericValue("bound_relax_factor", 0.0);
  o.SetStringValue("honor_original_bounds", "yes");
  o.SetStringValue("mu_strategy", "adaptive");
  o.SetStringValue("linear_solver", "mumps");
  o.SetNumericValue("bound_push", 1.0e-12);
  o.SetNumericValue("bound_frac", 1.0e-12);
  if (impl_->app->Initialize() != Ipopt::Solve_Succeeded) {
    throw std::runtime_error("mpca-slip-ipopt: Ipopt failed to initialise");
  }
}

MpcaIpoptReference::~MpcaIpoptReference() = default;

MpcaReferenceResult MpcaIpoptReference::solve(const MpcaCgmres& solver, double t, const MpcaSlipProblem::X& x0,
                                              Stacked& u) noexcept {
  MpcaReferenceResult r;
  try {
    Ipopt::SmartPtr<MpcaTnlp> nlp = new MpcaTnlp(solver, t, x0, u);
    const Ipopt::ApplicationReturnStatus st = impl_->app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    r.ok = (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) && nlp->result_valid();
    if (nlp->result_valid()) u = nlp->result();
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = impl_->app->Statistics();
    if (IsValid(stats)) {
      r.iterations = stats->IterationCount();
      r.objective = stats->FinalObjective();
    }
  } catch (...) {
    r.ok = false;
  }
  return r;
}

}  // namespace ev4wd

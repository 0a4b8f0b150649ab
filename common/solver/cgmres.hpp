// Continuation / GMRES (C/GMRES) nonlinear MPC solver: Ohtsuka, Automatica 40 (2004) 563-574, as used by
// seed 001 (Table I: kmax = 4; Table II / Section 3.4.2-3: initialisation by solving the optimality conditions).
//
// The horizon [t, t + T] is split into N equal divisions dtau = T / N. With U = (u_0, ..., u_{N-1}) the
// optimality residual F(U, x, t) (seed 001 eq. 34) is built by
//   x_0 = x,                x_{i+1} = x_i + D f(t_i, x_i, u_i) dtau                 (eq. 32, forward Euler if D = I)
//   lambda_N = phi_x(x_N),  lambda_i = lambda_{i+1} + H_x(t_i, x_i, u_i, D lambda_{i+1}) dtau   (eq. 33)
//   F_i = H_u(t_i, x_i, u_i, D lambda_{i+1})                                                    (eq. 34/36)
// which is exactly (1/dtau) times the gradient of the discretised cost sum_i L(x_i, u_i) dtau + phi(x_N) under
// that state recursion, so F = 0 is the discrete problem's first-order optimality condition. (Seed 001's eq. 33
// evaluates H_x at tau + 1; we use Ohtsuka's form above, which is the exact discrete adjoint.)
// D = diag(d(dtau)) is the identity (forward Euler) unless the problem supplies `prediction_gain(dtau)`: a
// per-state step gain held fixed over the horizon (independent of x and u), e.g. d = (1 - exp(-s dtau)) / (s dtau)
// for an exponential Euler step of a state with a stiff relaxation rate s (a frozen-Jacobian exponential /
// Rosenbrock-W step). Because D does not depend on x or u, the exact adjoint of x + D f dtau is the one above
// with lambda replaced by D lambda inside H_x and H_u; this needs H = L + lambda' f, i.e. hx and hu affine in
// lambda (true for every Hamiltonian). prediction_step() is the recursion's step, for cost evaluations elsewhere.
//
// Continuation (eq. 37-38): choose dU/dt so that dF/dt = -zeta F, i.e. solve
//   F_U dU/dt = -zeta F - F_x xdot - F_t
// with every Jacobian product replaced by a forward difference of step h (Ohtsuka's FDGMRES), by at most kmax
// GMRES iterations started from the previous dU/dt; then U += dU/dt * sample_time (Table I step 5).
//
// The Problem type supplies (all const, all fixed-size, no allocation):
//   static constexpr int kNx, kNu;   // state and input dimension (inputs include any slack / dummy variables)
//   Eigen::Matrix<double,kNx,1> f(double t, const X& x, const U& u) const;              // state equation
//   Eigen::Matrix<double,kNx,1> hx(double t, const X& x, const U& u, const X& lambda) const;  // dH/dx
//   Eigen::Matrix<double,kNu,1> hu(double t, const X& x, const U& u, const X& lambda) const;  // dH/du
//   Eigen::Matrix<double,kNx,1> phix(double t, const X& x) const;                       // terminal cost gradient
// Optional: `Eigen::Matrix<double,kNx,1> prediction_gain(double dtau) const`: the diagonal D above.
// Optional: `bool strictly_feasible(const U& u) const` (e.g. inside every log barrier's domain). When present,
// each update's step U += dU/dt dt is halved until every stage is strictly feasible (a fraction-to-boundary
// safeguard: the continuation is a linearisation and can overshoot a barrier in one discrete step).
// Time-varying data (references, measured loads, ...) live in the problem object: mutate them through
// `problem()` between updates. Every buffer here is a fixed-size member: construction is the only allocation
// (none on the heap unless the solver object itself is heap-allocated), and update() never allocates.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <concepts>

namespace ev4wd {

/// Settings, validated by Cgmres::validate(). Times in seconds.
struct CgmresSettings {
  double horizon_s = 0.06;        ///< T (seed 001: Np dt = 6 x 10 ms)
  double horizon_rise_1_s = 0.0;  ///< alpha of T(t) = T (1 - exp(-alpha (t - t0))); 0 = constant horizon
  double zeta_1_s = 100.0;        ///< stabilisation of F = 0 (Ohtsuka recommends about 1 / sample time)
  double fd_step_s = 1.0e-6;      ///< forward-difference step h (in time units; also scales U directions)
  int kmax = 4;                   ///< GMRES iterations per update (seed 001 Table I)
  double sample_time_s = 0.01;    ///< dt between updates (seed 001 Table III)
  int init_max_newton_iterations = 50;
  double init_tolerance = 1.0e-10;  ///< on ||F|| (or ||H_u|| for the single-stage start)
};

enum class CgmresError { kNone, kBadHorizon, kBadZeta, kBadFdStep, kBadKmax, kBadSampleTime };

enum class CgmresStatus {
  kNotInitialised,
  kOk,
  kInitNotConverged,  ///< Newton stopped at the iteration limit; U holds the best point found
  kNonFinite,         ///< a non-finite residual (e.g. a barrier left its domain); U was left unchanged
  kNoFeasibleStep,    ///< every scaled step left the feasible set (strictly_feasible); U was left unchanged
};

template <class Problem>
concept HasStrictFeasibility = requires(const Problem& p, const Eigen::Matrix<double, Problem::kNu, 1>& u) {
  { p.strictly_feasible(u) } -> std::convertible_to<bool>;
};

template <class Problem>
concept HasPredictionGain = requires(const Problem& p, double dtau) {
  { p.prediction_gain(dtau) } -> std::convertible_to<Eigen::Matrix<double, Problem::kNx, 1>>;
};

struct CgmresInfo {
  CgmresStatus status = CgmresStatus::kNotInitialised;
  double step_scale = 1.0;           ///< fraction of dU/dt dt applied (< 1 when the feasibility safeguard cut it)
  double residual_norm = 0.0;        ///< ||F(U, x, t)|| at the start of the update (or at the end of init)
  double gmres_residual_norm = 0.0;  ///< GMRES residual of the linear system after the iterations
  int gmres_iterations = 0;
  int newton_iterations = 0;  ///< initialisation only
};

template <class Problem, int N>
class Cgmres {
 public:
  static constexpr int kNx = Problem::kNx;
  static constexpr int kNu = Problem::kNu;
  static constexpr int kDim = kNu * N;
  static_assert(N >= 1 && kNx >= 1 && kNu >= 1, "dimensions must be positive");

  using State = Eigen::Matrix<double, kNx, 1>;
  using Input = Eigen::Matrix<double, kNu, 1>;
  using Stacked = Eigen::Matrix<double, kDim, 1>;

  Cgmres(const Problem& problem, const CgmresSettings& settings) : problem_(problem), settings_(settings) {
    error_ = validate(settings);
    u_.setZero();
    udot_.setZero();
  }

  [[nodiscard]] static CgmresError validate(const CgmresSettings& s) {
    if (!(s.horizon_s > 0.0) || !(s.horizon_rise_1_s >= 0.0)) return CgmresError::kBadHorizon;
    if (!(s.zeta_1_s > 0.0)) return CgmresError::kBadZeta;
    if (!(s.fd_step_s > 0.0)) return CgmresError::kBadFdStep;
    if (s.kmax < 1 || s.kmax > kDim) return CgmresError::kBadKmax;
    if (!(s.sample_time_s > 0.0)) return CgmresError::kBadSampleTime;
    return CgmresError::kNone;
  }

  [[nodiscard]] CgmresError error() const { return error_; }
  [[nodiscard]] const CgmresSettings& settings() const { return settings_; }
  [[nodiscard]] Problem& problem() { return problem_; }
  [[nodiscard]] const Problem& problem() const { return problem_; }

  /// The whole input sequence U (stacked u_0 .. u_{N-1}) and its first element (what is applied).
  [[nodiscard]] const Stacked& stacked_input() const { return u_; }
  [[nodiscard]] Input input() const { return u_.template head<kNu>(); }
  [[nodiscard]] const Stacked& stacked_input_rate() const { return udot_; }

  /// Horizon length at time t: T (1 - exp(-alpha (t - t0))), or T when alpha = 0.
  [[nodiscard]] double horizon_at(double t) const {
    if (settings_.horizon_rise_1_s <= 0.0) return settings_.horizon_s;
    return settings_.horizon_s * (1.0 - std::exp(-settings_.horizon_rise_1_s * (t - t0_)));
  }

  /// Optimality residual F(U, x, t) of seed 001 eq. 34 (see the file comment). Public for tests and diagnostics.
  void optimality_residual(double t, const State& x, const Stacked& U, Stacked& F) const {
    const double dtau = horizon_at(t) / N;
    const State d = prediction_gain(dtau);
    xs_[0] = x;
    for (int i = 0; i < N; ++i) {
      const double ti = t + i * dtau;
      xs_[i + 1] = xs_[i] + d.cwiseProduct(problem_.f(ti, xs_[i], U.template segment<kNu>(i * kNu))) * dtau;
    }
    State lambda = problem_.phix(t + N * dtau, xs_[N]);
    for (int i = N - 1; i >= 0; --i) {
      const double ti = t + i * dtau;
      const Input ui = U.template segment<kNu>(i * kNu);
      const State d_lambda = d.cwiseProduct(lambda);  // the adjoint of x + D f dtau (file comment)
      F.template segment<kNu>(i * kNu) = problem_.hu(ti, xs_[i], ui, d_lambda);
      lambda = lambda + problem_.hx(ti, xs_[i], ui, d_lambda) * dtau;
    }
  }

  /// The step gain D of the state recursion (all ones = forward Euler when the problem has no prediction_gain).
  [[nodiscard]] State prediction_gain(double dtau) const {
    if constexpr (HasPredictionGain<Problem>) {
      return problem_.prediction_gain(dtau);
    } else {
      return State::Ones();
    }
  }

  /// One step of the residual's state recursion: x + D f(t, x, u) dtau (eq. 32 with the problem's step gain).
  [[nodiscard]] State prediction_step(double t, const State& x, const Input& u, double dtau) const {
    return x + prediction_gain(dtau).cwiseProduct(problem_.f(t, x, u)) * dtau;
  }

  /// Predicted states x_0 .. x_N of the last residual evaluation (diagnostics).
  [[nodiscard]] const State& predicted_state(int i) const { return xs_[i]; }

  /// Seed 001 Section 3.4.2-3 / Table II and Ohtsuka's start: solve the optimality condition of the horizon
  /// shrunk to zero, H_u(t, x, u, phi_x(x)) = 0, by damped Newton from `u_guess`, then U = 1_N (x) u*.
  /// Use when the problem's own start (e.g. seed 001's KKT clamp for its QP) is not available.
  CgmresInfo initialize_single_stage(double t, const State& x, const Input& u_guess) {
    t0_ = t;
    CgmresInfo info;
    const State lambda = problem_.phix(t, x);
    Input u = u_guess;
    Input g = problem_.hu(t, x, u, lambda);
    if (!g.allFinite()) return non_finite(info);
    int it = 0;
    for (; it < settings_.init_max_newton_iterations && g.norm() > settings_.init_tolerance; ++it) {
      Eigen::Matrix<double, kNu, kNu> jac;
      for (int j = 0; j < kNu; ++j) {
        double h = newton_fd_step(u);
        Input gp;
        for (int attempt = 0; attempt < 12; ++attempt, h /= 16.0) {  // shrink probes that leave a barrier
          Input up = u;
          up[j] += h;
          gp = problem_.hu(t, x, up, lambda);
          if (gp.allFinite()) break;
        }
        jac.col(j) = (gp - g) / h;
      }
      const Input step = -jac.fullPivLu().solve(g);
      if (!damped_accept(step, g.norm(), u, g, [&](const Input& cand) { return problem_.hu(t, x, cand, lambda); })) {
        break;
      }
    }
    for (int i = 0; i < N; ++i) u_.template segment<kNu>(i * kNu) = u;
    udot_.setZero();
    optimality_residual(t, x, u_, f_);
    info.newton_iterations = it;
    info.residual_norm = f_.norm();
    info.status = g.norm() <= settings_.init_tolerance ? CgmresStatus::kOk : CgmresStatus::kInitNotConverged;
    initialised_ = true;
    return info;
  }

  /// Solve F(U, x, t) = 0 over the whole horizon by damped Newton with a forward-difference Jacobian (dense,
  /// kDim x kDim, fixed-size). The most accurate start; also the independent reference in tests.
  CgmresInfo initialize_full_horizon(double t, const State& x, const Stacked& U_guess) {
    t0_ = t;
    CgmresInfo info;
    Stacked U = U_guess;
    Stacked g;
    optimality_residual(t, x, U, g);
    if (!g.allFinite()) return non_finite(info);
    int it = 0;
    for (; it < settings_.init_max_newton_iterations && g.norm() > settings_.init_tolerance; ++it) {
      for (int j = 0; j < kDim; ++j) {
        double h = newton_fd_step(U);
        for (int attempt = 0; attempt < 12; ++attempt, h /= 16.0) {  // shrink probes that leave a barrier
          Stacked up = U;
          up[j] += h;
          optimality_residual(t, x, up, work_);
          if (work_.allFinite()) break;
        }
        jac_.col(j) = (work_ - g) / h;
      }
      const Stacked step = -jac_.fullPivLu().solve(g);
      if (!damped_accept(step, g.norm(), U, g, [&](const Stacked& cand) {
            Stacked r;
            optimality_residual(t, x, cand, r);
            return r;
          })) {
        break;
      }
    }
    u_ = U;
    udot_.setZero();
    info.newton_iterations = it;
    info.residual_norm = g.norm();
    info.status = g.norm() <= settings_.init_tolerance ? CgmresStatus::kOk : CgmresStatus::kInitNotConverged;
    initialised_ = true;
    return info;
  }

  /// Set U directly (warm start from elsewhere, e.g. seed 001's Table II KKT solution repeated N times).
  void set_stacked_input(double t, const Stacked& U) {
    t0_ = t;
    u_ = U;
    udot_.setZero();
    initialised_ = true;
  }

  /// One continuation step (Table I steps 3-5) with xdot taken from the model, xdot = f(t, x, u_0).
  CgmresInfo update(double t, const State& x) {
    const State xdot = problem_.f(t, x, u_.template head<kNu>());
    return update(t, x, xdot);
  }

  /// One continuation step with a given state derivative (e.g. the measured (x(t) - x(t - dt)) / dt of Table I).
  CgmresInfo update(double t, const State& x, const State& xdot) {
    CgmresInfo info;
    if (!initialised_) {
      info.status = CgmresStatus::kNotInitialised;
      return info;
    }
    const double h = settings_.fd_step_s;
    const State xh = x + h * xdot;
    const double th = t + h;
    optimality_residual(t, x, u_, f_);      // F(U, x, t)
    optimality_residual(th, xh, u_, fxh_);  // F(U, x + h xdot, t + h)
    if (!f_.allFinite() || !fxh_.allFinite()) return non_finite(info);
    info.residual_norm = f_.norm();

    // b = -zeta F - (F(U, x+h xdot, t+h) - F(U, x, t)) / h ;  A v = (F(U + h v, x+h xdot, t+h) - F(U, xh, th)) / h
    b_ = -settings_.zeta_1_s * f_ - (fxh_ - f_) / h;
    // Initial guess: the previous dU/dt.
    if (!directional_derivative(th, xh, udot_, w_)) return non_finite(info);
    r_ = b_ - w_;

    const int kmax = settings_.kmax;
    const double beta = r_.norm();
    int k_done = 0;
    if (beta > 0.0 && std::isfinite(beta)) {
      v_.col(0) = r_ / beta;
      g_.setZero();
      g_[0] = beta;
      for (int k = 0; k < kmax; ++k) {
        if (!directional_derivative(th, xh, v_.col(k), w_)) return non_finite(info);
        for (int j = 0; j <= k; ++j) {  // modified Gram-Schmidt
          hess_(j, k) = w_.dot(v_.col(j));
          w_ -= hess_(j, k) * v_.col(j);
        }
        const double wn = w_.norm();
        hess_(k + 1, k) = wn;
        for (int j = 0; j < k; ++j) {  // previous Givens rotations on the new column
          const double a = hess_(j, k);
          const double c = hess_(j + 1, k);
          hess_(j, k) = cos_[j] * a + sin_[j] * c;
          hess_(j + 1, k) = -sin_[j] * a + cos_[j] * c;
        }
        const double denom = std::hypot(hess_(k, k), hess_(k + 1, k));
        if (!(denom > 0.0)) break;
        cos_[k] = hess_(k, k) / denom;
        sin_[k] = hess_(k + 1, k) / denom;
        hess_(k, k) = denom;
        hess_(k + 1, k) = 0.0;
        g_[k + 1] = -sin_[k] * g_[k];
        g_[k] = cos_[k] * g_[k];
        k_done = k + 1;
        if (!(wn > 1.0e-14 * beta) || k + 1 >= kDim) break;  // lucky breakdown or full Krylov space
        v_.col(k + 1) = w_ / wn;
      }
      // Back substitution on the k_done x k_done upper triangle.
      for (int i = k_done - 1; i >= 0; --i) {
        double s = g_[i];
        for (int j = i + 1; j < k_done; ++j) s -= hess_(i, j) * y_[j];
        y_[i] = s / hess_(i, i);
      }
      for (int i = 0; i < k_done; ++i) udot_ += y_[i] * v_.col(i);
      info.gmres_residual_norm = std::abs(g_[k_done]);
    }
    info.gmres_iterations = k_done;
    if (!udot_.allFinite()) {
      udot_.setZero();
      return non_finite(info);
    }
    if constexpr (HasStrictFeasibility<Problem>) {
      double scale = 1.0;
      bool ok = false;
      for (int halvings = 0; halvings < 40 && !ok; ++halvings) {
        work_ = u_ + (scale * settings_.sample_time_s) * udot_;
        ok = all_stages_feasible(work_);
        if (!ok) scale *= 0.5;
      }
      if (!ok) {
        udot_.setZero();
        info.status = CgmresStatus::kNoFeasibleStep;
        info.step_scale = 0.0;
        return info;
      }
      udot_ *= scale;
      info.step_scale = scale;
    }
    u_ += udot_ * settings_.sample_time_s;
    info.status = CgmresStatus::kOk;
    return info;
  }

 private:
  /// out = (F(U + h v, xh, th) - F(U, xh, th)) / h with fxh_ = F(U, xh, th). Near a log barrier's boundary the
  /// probe U + h v can leave its domain: then h is divided by 16 (up to 8 times) for this product.
  bool directional_derivative(double th, const State& xh, const Stacked& v, Stacked& out) {
    double h = settings_.fd_step_s;
    for (int attempt = 0; attempt < 8; ++attempt, h /= 16.0) {
      work_ = u_ + h * v;
      optimality_residual(th, xh, work_, fuh_);
      if (fuh_.allFinite()) {
        out = (fuh_ - fxh_) / h;
        return true;
      }
    }
    return false;
  }

  bool all_stages_feasible(const Stacked& U) const {
    if constexpr (HasStrictFeasibility<Problem>) {
      for (int i = 0; i < N; ++i) {
        if (!problem_.strictly_feasible(Input(U.template segment<kNu>(i * kNu)))) return false;
      }
    }
    return true;
  }

  template <class Vec>
  static double newton_fd_step(const Vec& u) {
    return 1.0e-7 * std::max(1.0, u.cwiseAbs().maxCoeff());
  }

  /// Backtracking on ||residual||: halve the step until the residual is finite and decreases.
  template <class Vec, class Residual>
  static bool damped_accept(const Vec& step, double norm0, Vec& u, Vec& g, const Residual& residual) {
    double alpha = 1.0;
    for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
      const Vec cand = u + alpha * step;
      const Vec gc = residual(cand);
      if (gc.allFinite() && gc.norm() < norm0) {
        u = cand;
        g = gc;
        return true;
      }
    }
    return false;
  }

  static CgmresInfo non_finite(CgmresInfo info) {
    info.status = CgmresStatus::kNonFinite;
    return info;
  }

  Problem problem_;
  CgmresSettings settings_;
  CgmresError error_ = CgmresError::kNone;
  bool initialised_ = false;
  double t0_ = 0.0;

  Stacked u_;     ///< U
  Stacked udot_;  ///< dU/dt of the last update (warm start of the next GMRES)
  // Workspace (fixed-size).
  mutable State xs_[N + 1];
  Stacked f_, fxh_, fuh_, b_, r_, w_, work_;
  Eigen::Matrix<double, kDim, kDim + 1> v_;
  Eigen::Matrix<double, kDim + 1, kDim> hess_;
  Eigen::Matrix<double, kDim + 1, 1> g_;
  Eigen::Matrix<double, kDim, 1> cos_, sin_, y_;
  Eigen::Matrix<double, kDim, kDim> jac_;
};

}  // namespace ev4wd

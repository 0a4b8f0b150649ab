// Seed 001's MPCA (eqs. 19-29) as a C/GMRES problem (see cgmres.hpp for the interface).
//
//   state x = (kappa_1..4), slip dynamics (eq. 9), with the wheel speeds w_i, wheel-centre accelerations a_xi and
//   slip stiffnesses C_xi frozen over the horizon at their measured / estimated values:
//     dkappa_i/dt = (T_i - R C_xi kappa_i) / (J w_i) (kappa_i + 1) - a_xi / (w_i R) (kappa_i + 1)^2
//   input u~ = (T_1, T_2); the equality constraint chi u = (T_tot, dM) (eq. 22) is eliminated (eqs. 25-26):
//     T_3 = T_tot/2 - R dM / d_s - T_1,   T_4 = T_tot/2 + R dM / d_s - T_2
//   (our copy's eqs. 31-32 swap the signs of the R dM / d_s terms for kappa_3, kappa_4; we follow eqs. 22 and 25.)
//   stage cost (eqs. 20-21, 29):
//     l = sum_i q_i (v_xi kappa_i)^2 ((T_i - J dw_i/dt) / R)^2 + sum_i r_i (T_i - T_i(t0 - dt))^2
//         - rho [ln(-h_1(u~_1)) + ln(-h_2(u~_2))]
//   torque limits (eq. 24): u_max,i = min(T_max, R sqrt(eta mu^2 Fz_i^2 - Fy_i^2)), u_min,i = max(T_min, -...),
//     the root taken as 0 when its argument is negative; (eq. 27) the box of u~ that keeps T_3, T_4 in theirs;
//     (eq. 28) h_j = (u~_j - c_j)^2 - r_j^2 <= 0. No terminal cost (Section 3.4.2).
//   Hamiltonian H = l + lambda' f (eq. 30): hx is eq. 31, hu is eq. 36 (with the barrier's gradient).
//   Prediction (eq. 32): seed 001 steps eq. 9 by forward Euler over dtau = dt = 10 ms. Its linearised slip
//   relaxation rate s_i = -df_i/dkappa_i ~ r_w C_xi (1 + 2 kappa_i) / (J w_i) grows as 1 / w_i (~85 1/s at
//   80 km/h, ~800 1/s at 20 km/h with vehicle A), and forward Euler diverges once s_i dtau > 2. We use instead
//   the exponential Euler step with the rate frozen per sample (prediction_gain, see cgmres.hpp):
//     kappa_i <- kappa_i + dtau f_i(kappa, u~) (1 - exp(-s_i dtau)) / (s_i dtau),
//   s_i = max(0, -df_i/dkappa_i) at the measured slip (slip_linearisation) and T_i(t0 - dt). It is exact for the
//   linearised relaxation, keeps eq. 9's equilibria, is first-order consistent with eq. 9 for any s_i (gain -> 1
//   as s_i dtau -> 0: forward Euler at high speed), and decays monotonically for every rate: s_i dtau -> inf
//   gives the quasi-static slip in one step. With s_i frozen (independent of kappa and u~) the exact discrete
//   adjoint is eqs. 31, 36 with lambda replaced by d lambda, which Cgmres does; hx and hu are unchanged.
//   `exponential_slip_step = false` restores the paper's forward Euler (d = 1).
//   Initialisation (eq. 41, Table II): the single-step problem min l(x(0), u~) (without the barrier) subject to
//     u~_min + xi <= u~ <= u~_max - xi is a separable strictly convex QP (u~_1 only enters T_1 and T_3, u~_2 only
//     T_2 and T_4), so Table II's two steps reduce to: the unconstrained minimiser, clamped per component.
//
// Set the per-sample data with set_data() before each C/GMRES update; it precomputes the bounds (no allocation).
#pragma once

#include <Eigen/Core>

#include "core/types.hpp"

namespace ev4wd {

struct MpcaSlipParams {
  double wheel_radius_m = 0.308;                       ///< r_w (Table III)
  double track_m = 1.675;                              ///< d_s
  double wheel_inertia_kg_m2 = 2.5;                    ///< J_s
  PerWheel<double> q{1.0, 1.0, 2.0, 2.0};              ///< slip-power weights (Table III)
  PerWheel<double> r{1000.0, 1000.0, 2000.0, 2000.0};  ///< torque-change weights (Table III)
  double rho = 0.001;                                  ///< barrier weight (Table III)
  double friction_margin = 0.85;                       ///< eta of eq. 24
  double torque_max_nm = 540.0;                        ///< IWM limits (Table III)
  double torque_min_nm = -540.0;
  double init_offset_nm = 1.0e-10;     ///< xi of eq. 41
  double min_box_width_nm = 1.0e-6;    ///< an empty / collapsed u~ box is widened to this (flagged)
  double min_wheel_speed_rad_s = 1.0;  ///< |w_i| floor in the 1/w_i of eq. 9
  /// Exponential Euler prediction of eq. 9 (stable at any wheel speed); false: the paper's forward Euler.
  bool exponential_slip_step = true;
};

/// What the problem needs at each sample (from the estimator, the motors and the upper level).
struct MpcaSlipData {
  PerWheel<double> slip_stiffness_n{50e3, 50e3, 50e3, 50e3};  ///< C_xi (eq. 18)
  PerWheel<double> vertical_load_n{3500.0, 3500.0, 3500.0, 3500.0};
  PerWheel<double> lateral_force_n{};  ///< F_yi for eq. 24
  double mu = 0.85;
  PerWheel<double> omega_rad_s{};         ///< w_i
  PerWheel<double> omega_dot_rad_s2{};    ///< dw_i/dt in l_1 (held over the horizon)
  PerWheel<double> vx_centre_m_s{};       ///< v_xi (eq. 15)
  PerWheel<double> ax_centre_m_s2{};      ///< a_xi
  PerWheel<double> torque_prev_nm{};      ///< T_i(t0 - dt) of l_2
  double total_torque_nm = 0.0;           ///< T_tot
  double yaw_moment_nm = 0.0;             ///< dM
  PerWheel<double> slip_linearisation{};  ///< kappa_i at which the prediction's relaxation rate is taken (measured)
};

/// Bounds of eqs. 24 and 27.
struct MpcaSlipBounds {
  PerWheel<double> u_max_nm{};
  PerWheel<double> u_min_nm{};
  Eigen::Vector2d ut_max_nm = Eigen::Vector2d::Zero();
  Eigen::Vector2d ut_min_nm = Eigen::Vector2d::Zero();
  Eigen::Vector2d offset_nm = Eigen::Vector2d::Zero();  ///< Z_2 entries: T_3 = offset_0 - T_1, T_4 = offset_1 - T_2
  bool widened = false;                                 ///< the demanded (T_tot, dM) is not reachable inside the limits
};

class MpcaSlipProblem {
 public:
  static constexpr int kNx = 4;
  static constexpr int kNu = 2;
  using X = Eigen::Matrix<double, kNx, 1>;
  using U = Eigen::Matrix<double, kNu, 1>;
  using Torques = Eigen::Matrix<double, 4, 1>;

  explicit MpcaSlipProblem(const MpcaSlipParams& params = MpcaSlipParams{}) : params_(params) { set_data(data_); }

  void set_data(const MpcaSlipData& data);
  [[nodiscard]] const MpcaSlipData& data() const { return data_; }
  [[nodiscard]] const MpcaSlipBounds& bounds() const { return bounds_; }
  [[nodiscard]] const MpcaSlipParams& params() const { return params_; }

  /// Eq. 26: u = Z_1 u~ + Z_2.
  [[nodiscard]] Torques torques(const U& ut) const {
    return Torques(ut[0], ut[1], bounds_.offset_nm[0] - ut[0], bounds_.offset_nm[1] - ut[1]);
  }
  [[nodiscard]] bool strictly_feasible(const U& ut) const;

  // C/GMRES interface.
  [[nodiscard]] X f(double t, const X& x, const U& ut) const;
  [[nodiscard]] X hx(double t, const X& x, const U& ut, const X& lambda) const;
  [[nodiscard]] U hu(double t, const X& x, const U& ut, const X& lambda) const;
  [[nodiscard]] X phix(double, const X&) const { return X::Zero(); }
  /// Step gain d of the horizon prediction x + d f dtau (eq. 32 with the exponential step; ones = forward Euler).
  [[nodiscard]] X prediction_gain(double dtau) const;

  /// s_i = max(0, -df_i/dkappa_i) of eq. 9 at (slip_linearisation, T_i(t0 - dt)), 1/s; frozen over the horizon.
  [[nodiscard]] const PerWheel<double>& relaxation_rate_1_s() const { return relaxation_rate_1_s_; }

  /// Stage cost l of eq. 29 including the barrier (+inf outside).
  [[nodiscard]] double stage_cost(const X& x, const U& ut) const;

  /// Eq. 41 / Table II: the single-step KKT start (repeat it over the horizon: U(0) = 1_Np (x) u~*).
  [[nodiscard]] U kkt_initial_input(const X& x0) const;

 private:
  MpcaSlipParams params_;
  MpcaSlipData data_;
  MpcaSlipBounds bounds_;
  PerWheel<double> inv_omega_{};  ///< 1 / w_i with the floor
  PerWheel<double> relaxation_rate_1_s_{};
  mutable double gain_dtau_s_ = -1.0;  ///< dtau of the cached prediction gain (< 0: none; reset by set_data)
  mutable X gain_ = X::Ones();
};

}  // namespace ev4wd

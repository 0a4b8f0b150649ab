// Upper-level direct-yaw-moment control of seed 001 (Section 3.2): LQR on the 2-DOF bicycle model.
//
//   model (eqs. 1-2):  d/dt [beta; r] = A [beta; r] + B dM + D delta,   B = [0; 1/Iz],  D = [2Cf/(m vx); 2 lf Cf/Iz]
//     A = [[-2(Cf+Cr)/(m vx),          -2(lf Cf - lr Cr)/(m vx^2) - 1],
//          [-2(lf Cf - lr Cr)/Iz,      -2(lf^2 Cf + lr^2 Cr)/(Iz vx)]]      (Cf, Cr per tire; la = lf, lb = lr)
//   cornering stiffness (eq. 3):  Cf = mu Cf0 Fzf / Fzf0,  Cr = mu Cr0 Fzr / Fzr0
//   per-tire loads (eq. 4):  Fzf = (m g lr - m ax h) / (2L),  Fzr = (m g lf + m ax h) / (2L)
//     (our copy prints lb in both numerators: garbled; the rear load has lf, as in Rajamani 2006)
//   reference (eqs. 11-12):  beta_r = 0,  r_r = clamp(vx delta / (L (1 + K vx^2)), +-0.85 mu g / vx)
//     with K the understeer gradient of the model above, K = m (lr/Cf - lf/Cr) / (2 L^2): then r_r is exactly the
//     model's steady-state yaw rate (tested). Our copy prints K_r = m (la/Cr - lb/Cf) / L^2: the opposite sign
//     (over/understeer swapped) and per-axle stiffness; we take the model-consistent form.
//   error system (eq. 13):  de/dt = A e + B dM,  e = [beta - beta_r; r - r_r]
//   cost (eq. 14):  J = int e'Qe + R dM^2,  Q = diag(100, 1e7),  R = 1e-3  ->  dM = -K e  (the paper writes
//     dM = K_lqr e with the sign folded into K_lqr), saturated to |dM| <= 4000 N m (Table III).
//   Optional feedforward (off by default: the paper's eq. 13 has none): dM_ff = -Iz (a22 r_r + d2 delta), which makes
//     the reference an equilibrium of the yaw equation when beta = 0.
//
// Gains are rescheduled only when vx, mu or ax moved by more than a threshold since the last Riccati solve
// (the schedule is explicit state passed to step(); everything is fixed-size, no allocation).
#pragma once

#include <Eigen/Core>

#include "control/riccati.hpp"
#include "core/types.hpp"

namespace ev4wd {

struct LqrDycParams {
  // Vehicle B (seed 001 Table III; parameters.md).
  double mass_kg = 1412.0;
  double lf_m = 1.015;  ///< CoG to front axle (the paper's l_a)
  double lr_m = 1.895;  ///< CoG to rear axle (l_b)
  double yaw_inertia_kg_m2 = 1536.7;
  double cog_height_m = 0.55;  ///< not in the paper (parameters.md)
  // Eq. 3: per-tire cornering stiffness at the nominal load and mu = 1 (CommonRoad MF at Fz 2722 N: 59.7 kN/rad).
  double front_cornering_stiffness0_n_rad = 59.7e3;
  double rear_cornering_stiffness0_n_rad = 59.7e3;
  double front_nominal_load_n = 2722.0;
  double rear_nominal_load_n = 2722.0;
  // LQR (Table III).
  double q_sideslip = 100.0;
  double q_yaw_rate = 1.0e7;
  double r_yaw_moment = 1.0e-3;
  double yaw_moment_limit_nm = 4000.0;
  double yaw_rate_limit_factor = 0.85;  ///< eq. 12: |r_r| <= 0.85 mu g / vx
  bool use_feedforward = false;
  // Safety and scheduling.
  double min_speed_m_s = 2.0;       ///< below: no yaw moment (the model is singular at vx = 0)
  double min_load_fraction = 0.05;  ///< per-tire loads floored at this fraction of the static load
  double reschedule_speed_m_s = 0.2;
  double reschedule_mu = 0.01;
  double reschedule_ax_m_s2 = 0.2;
};

/// Linearised 2-DOF model at one operating point (eqs. 1-4).
struct BicycleModel {
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  double front_load_n = 0.0;  ///< per tire, eq. 4
  double rear_load_n = 0.0;
  double front_cornering_stiffness_n_rad = 0.0;  ///< per tire, eq. 3
  double rear_cornering_stiffness_n_rad = 0.0;
  double understeer_gradient_s2_m2 = 0.0;  ///< K of r_ss = vx delta / (L (1 + K vx^2))
};

struct LqrDycInput {
  double vx_m_s = 0.0;
  double sideslip_rad = 0.0;  ///< beta (assumed estimated, Section 3.2)
  double yaw_rate_rad_s = 0.0;
  double steer_rad = 0.0;  ///< front wheel angle delta
  double mu = 0.85;        ///< road adhesion (assumed estimated)
  double ax_m_s2 = 0.0;    ///< measured longitudinal acceleration (eq. 4)
};

/// The gains and the operating point they were computed for: the controller's only state.
struct LqrGainSchedule {
  bool valid = false;
  double vx_m_s = 0.0;
  double mu = 0.0;
  double ax_m_s2 = 0.0;
  Eigen::RowVector2d k = Eigen::RowVector2d::Zero();
  double riccati_residual = 0.0;
  int solves = 0;  ///< how many Riccati solves so far (diagnostics)
};

struct LqrDycOutput {
  double yaw_moment_nm = 0.0;  ///< saturated demand dM
  double yaw_moment_unsaturated_nm = 0.0;
  double unallocated_yaw_moment_nm = 0.0;  ///< unsaturated - saturated
  double feedforward_nm = 0.0;
  double ref_yaw_rate_rad_s = 0.0;  ///< eq. 12
  double ref_sideslip_rad = 0.0;    ///< 0 (Section 3.2)
  bool saturated = false;
  bool active = false;  ///< false below min_speed_m_s or when no valid gain exists
};

class LqrDyc {
 public:
  explicit LqrDyc(const LqrDycParams& params) : params_(params) {}
  [[nodiscard]] const LqrDycParams& params() const { return params_; }

  /// Per-tire static and dynamic loads, eq. 4 (floored at min_load_fraction of static).
  [[nodiscard]] BicycleModel model(double vx_m_s, double mu, double ax_m_s2) const;

  /// Eq. 12 with the saturation 0.85 mu g / vx.
  [[nodiscard]] double reference_yaw_rate_rad_s(const BicycleModel& m, double vx_m_s, double mu,
                                                double steer_rad) const;

  /// Solve eq. 14 at one operating point.
  [[nodiscard]] LqrGainSchedule compute_gains(double vx_m_s, double mu, double ax_m_s2) const;

  /// True when the schedule must be recomputed for this input.
  [[nodiscard]] bool needs_reschedule(const LqrGainSchedule& schedule, const LqrDycInput& in) const;

  /// One control step. Updates `schedule` in place when the operating point moved beyond the thresholds.
  [[nodiscard]] LqrDycOutput step(const LqrDycInput& in, LqrGainSchedule& schedule) const;

 private:
  LqrDycParams params_;
};

}  // namespace ev4wd

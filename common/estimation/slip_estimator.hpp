// Tire slip and longitudinal slip-stiffness estimator of seed 001 (Section 3.3, eqs. 5-6, 15-18).
//
//   wheel-centre longitudinal speeds (eq. 15; our copy labels the second line v_x1 again, it is v_x2):
//     v_x1,2 = (vx -+ ds/2 r) cos(delta) + (vy + lf r) sin(delta)    (vy = vx tan(beta))
//     v_x3,4 = vx -+ ds/2 r
//   slip ratio (eq. 6): kappa_i = (w_i R - v_xi) / v_xi. The paper also offers integrating eq. 8; we use the
//     algebraic eq. 6 (no drift). Below min_speed_m_s the denominator is held at +-min_speed_m_s (continuous at
//     the threshold, finite at standstill) and the sample is flagged `low_speed` and not used by the RLS.
//   force (eq. 16): F_xi = 1/(eps s + 1) (T_i - J s w_i) / R, realised without differentiating raw w:
//     s/(eps s + 1) w = d/dt w_f, w_f = w through the lag, taken as (w_f[k] - w_f[k-1]) / dt (exact for a ramp).
//     The lag is discretised exactly (ZOH).
//   stiffness (eqs. 17-18): scalar forgetting-factor RLS on Z = F_xi, phi = kappa_i, theta = C_xi:
//     K = P phi / (eta + phi P phi),  P <- (1 - K phi) P / eta,  theta <- theta + K (Z - phi theta)
//     not updated at all (theta and P held) while |kappa_i| <= slip_dead_zone (the paper's kappa_thres) or the
//     sample is low-speed. P is capped at covariance_max (no wind-up under forgetting) and theta clamped to
//     [stiffness_min_n, stiffness_max_n].
//   Deviation, optional and on by default: the regressor kappa is passed through the same lag as the force, so
//     Z and phi carry the same phase (with a linear tire the regression is then exact); set
//     filter_regressor = false for the paper's unfiltered kappa.
#pragma once

#include "core/types.hpp"

namespace ev4wd {

struct SlipEstimatorParams {
  double track_m = 1.675;                      ///< d_s (vehicle B)
  double lf_m = 1.015;                         ///< l_a
  double wheel_radius_m = 0.308;               ///< r_w
  double wheel_inertia_kg_m2 = 2.5;            ///< J_s
  double force_filter_time_constant_s = 0.01;  ///< eps of eq. 16 (not given in the paper)
  bool filter_regressor = true;
  double forgetting_factor = 0.98;  ///< eta of eq. 18 (not given in the paper)
  double slip_dead_zone = 0.002;    ///< kappa_thres (not given in the paper)
  double min_speed_m_s = 1.0;
  double initial_stiffness_n = 50.0e3;  ///< per unit slip
  double initial_covariance = 1.0e10;   ///< (N per unit slip)^2
  double covariance_max = 1.0e12;
  double stiffness_min_n = 1.0e3;
  double stiffness_max_n = 1.0e6;
};

struct SlipEstimatorInput {
  double vx_m_s = 0.0;  ///< CoG velocity, vehicle frame
  double vy_m_s = 0.0;
  double yaw_rate_rad_s = 0.0;
  double steer_rad = 0.0;          ///< front wheel angle
  PerWheel<double> omega_rad_s{};  ///< wheel speeds (motor feedback)
  PerWheel<double> torque_nm{};    ///< applied wheel torques (motor feedback)
};

/// Per-wheel filter and RLS memory.
struct SlipWheelState {
  bool initialised = false;
  double force_lag_n = 0.0;      ///< 1/(eps s+1) T / R
  double omega_lag_rad_s = 0.0;  ///< 1/(eps s+1) w
  double slip_lag = 0.0;         ///< 1/(eps s+1) kappa
  double stiffness_n = 0.0;      ///< theta
  double covariance = 0.0;       ///< P
};

struct SlipEstimatorState {
  PerWheel<SlipWheelState> wheel{};
};

struct SlipWheelEstimate {
  double vx_centre_m_s = 0.0;  ///< eq. 15
  double slip = 0.0;           ///< eq. 6
  double force_n = 0.0;        ///< eq. 16
  double stiffness_n = 0.0;    ///< eq. 18 (held value when not updated)
  bool low_speed = false;      ///< slip denominator was floored
  bool in_dead_zone = false;
  bool updated = false;  ///< the RLS took this sample
};

struct SlipEstimatorOutput {
  PerWheel<SlipWheelEstimate> wheel{};
};

struct SlipRatio {
  double slip = 0.0;
  bool low_speed = false;
};

/// Eq. 15.
[[nodiscard]] PerWheel<double> wheel_centre_vx(const SlipEstimatorParams& p, double vx_m_s, double vy_m_s,
                                               double yaw_rate_rad_s, double steer_rad);

/// Eq. 6 with the low-speed fallback described above.
[[nodiscard]] SlipRatio slip_ratio(double omega_rad_s, double vx_centre_m_s, double wheel_radius_m,
                                   double min_speed_m_s);

/// One step of eq. 18 for one scalar regression (the dead zone is the caller's decision).
void ffrls_update(double z, double phi, double forgetting_factor, double covariance_max, double& theta,
                  double& covariance);

class SlipEstimator {
 public:
  explicit SlipEstimator(const SlipEstimatorParams& params) : params_(params) {}
  [[nodiscard]] const SlipEstimatorParams& params() const { return params_; }
  [[nodiscard]] SlipEstimatorState initial_state() const;
  /// One sample of length dt_s; `state` carries the filters and the RLS.
  [[nodiscard]] SlipEstimatorOutput step(const SlipEstimatorInput& in, double dt_s, SlipEstimatorState& state) const;

 private:
  SlipEstimatorParams params_;
};

}  // namespace ev4wd

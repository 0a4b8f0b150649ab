// The motion layer: driver (speed profile and steering, open loop or path following with preview), seed 000's
// reference model (linear 2-DOF yaw-rate reference) and vehicle dynamics controller (total Fx and Mz demands from
// the speed and yaw-rate errors). Seed 001's LQR yaw controller lives in its own component.
#pragma once

#include "model/vehicle.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd {

struct MotionDemandOut {
  double fx_total_n = 0.0;
  double mz_nm = 0.0;
  double vx_ref_m_s = 0.0;
  double ax_ref_m_s2 = 0.0;
  double yaw_rate_ref_rad_s = 0.0;
  double steer_rad = 0.0;            ///< road-wheel angle commanded by the driver
  double steering_wheel_rad = 0.0;
};

struct MotionParams {
  // Vehicle dynamics controller (seed 000 Fig. 3): PI on speed, P on yaw rate, with feedforward.
  double speed_kp_1_s = 2.0;          ///< Fx = m_eff (a_ref + kp e_v + ki int e_v) + resistances
  double speed_ki_1_s2 = 0.5;
  double speed_integral_limit_m_s = 2.0;
  double yaw_kp_1_s = 10.0;           ///< Mz = Iz (dr_ref/dt + kp e_r)
  double yaw_rate_ref_time_constant_s = 0.05;  ///< first-order lag of the reference model
  double max_road_wheel_rad = 0.6;
  bool yaw_control = true;
};

/// Seed 000's reference model: the linear 2-DOF (bicycle) steady-state yaw-rate gain
/// r_ss = vx delta / (L + K vx^2), K = m (lr / C_f - lf / C_r) / L, with axle cornering stiffnesses from the tire
/// data at the static loads, followed by a first-order lag.
class ReferenceModel {
 public:
  explicit ReferenceModel(const VehicleParams& p, double mu = 1.0);
  [[nodiscard]] double steady_state_yaw_rate(double vx_m_s, double steer_rad) const;
  [[nodiscard]] double understeer_gradient_s2_m() const { return k_us_; }
  [[nodiscard]] double front_axle_stiffness_n_rad() const { return cf_; }
  [[nodiscard]] double rear_axle_stiffness_n_rad() const { return cr_; }

 private:
  double l_;
  double cf_;
  double cr_;
  double k_us_;
};

struct MotionState {
  double speed_error_integral_m_s = 0.0;
  double yaw_rate_ref_rad_s = 0.0;
};

class MotionController {
 public:
  MotionController(const VehicleParams& vehicle, const Maneuver& maneuver, const MotionParams& params);

  /// The demand for time t from the measured vehicle state.
  MotionDemandOut step(MotionState& state, double t_s, const VehicleState& measured, double ts_s) const;

  /// Driver steering (road-wheel angle) at time t for the measured state.
  [[nodiscard]] double driver_steer_rad(double t_s, const VehicleState& s) const;

 private:
  VehicleParams vehicle_;
  Maneuver maneuver_;
  MotionParams params_;
  ReferenceModel reference_;
};

}  // namespace ev4wd

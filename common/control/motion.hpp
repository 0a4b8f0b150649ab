// The motion layer: driver (speed profile and steering, open loop or path following with preview), seed 000's
// reference model (linear 2-DOF yaw-rate reference) and vehicle dynamics controller (total Fx and Mz demands from
// the speed and yaw-rate errors). The yaw moment comes from the maneuver's upper controller: seed 000's P yaw-rate
// controller, or seed 001's LQR direct-yaw-moment controller (common/control/lqr_dyc.hpp, eqs. 1-4, 11-14).
#pragma once

#include <optional>

#include "control/lqr_dyc.hpp"
#include "model/vehicle.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd {

struct MotionDemandOut {
  double fx_total_n = 0.0;
  double mz_nm = 0.0;
  double vx_ref_m_s = 0.0;
  double ax_ref_m_s2 = 0.0;
  double yaw_rate_ref_rad_s = 0.0;
  double steer_rad = 0.0;  ///< road-wheel angle commanded by the driver
  double steering_wheel_rad = 0.0;
  double mz_unsaturated_nm = 0.0;    ///< before the upper controller's own limit (LQR: |dM| <= 4000 N m)
  double vx_ref_governed_m_s = 0.0;  ///< the speed reference the controller tracked (the profile's, or governed)
};

/// What the allocator said of the last step (AllocatorStatus), for the reference governor: `govern` when it was
/// degraded (fewer wheels, a faulty drive) and saturated; the part of Fx it could not give.
struct AllocationFeedback {
  bool govern = false;
  double fx_unallocated_n = 0.0;
};

struct MotionParams {
  // Vehicle dynamics controller (seed 000 Fig. 3): PI on speed, P on yaw rate, with feedforward.
  double speed_kp_1_s = 2.0;  ///< Fx = m_eff (a_ref + kp e_v + ki int e_v) + resistances
  double speed_ki_1_s2 = 0.5;
  double speed_integral_limit_m_s = 2.0;
  double yaw_kp_1_s = 10.0;                    ///< Mz = Iz (dr_ref/dt + kp e_r)
  double yaw_rate_ref_time_constant_s = 0.05;  ///< first-order lag of the reference model
  /// Reference governor (degraded allocation): how fast the lowered speed reference may return to the profile's.
  double governor_recovery_m_s2 = 0.5;
  /// ... and how fast it may be lowered: a shortfall of a few ticks (wheel states late on a loaded machine, a wheel
  /// left out for a moment) moves it little; a lasting one is taken off the demand within tens of ms.
  double governor_max_rate_m_s2 = 5.0;
  double governor_max_offset_m_s = 10.0;  ///< bound of the reference offset
  double max_road_wheel_rad = 0.6;
  bool yaw_control = true;
  /// Upper yaw controller; empty: the maneuver's own (Maneuver::upper_controller).
  std::optional<UpperController> upper_controller;
};

/// Seed 001's LQR parameters for a vehicle: Table III weights, the vehicle's mass, geometry and inertia.
LqrDycParams lqr_dyc_params(const VehicleParams& vehicle);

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
  double speed_ref_offset_m_s = 0.0;  ///< reference governor: profile minus governed reference (0: not governed)
  LqrGainSchedule lqr_schedule;       ///< the LQR's gains (seed 001 upper controller only)
};

class MotionController {
 public:
  MotionController(const VehicleParams& vehicle, const Maneuver& maneuver, const MotionParams& params);

  /// The demand for time t from the measured vehicle state.
  MotionDemandOut step(MotionState& state, double t_s, const VehicleState& measured, double ts_s) const;
  /// The same with the allocator's word on the last step: when it could not give the Fx asked for (degraded and
  /// saturated), the speed reference is lowered instead of the error integrated (docs/faults.md, "reference
  /// governor"). With fb.govern false and no offset left, the same numbers as step() above.
  MotionDemandOut step(MotionState& state, double t_s, const VehicleState& measured, double ts_s,
                       const AllocationFeedback& fb) const;

  /// Driver steering (road-wheel angle) at time t for the measured state.
  [[nodiscard]] double driver_steer_rad(double t_s, const VehicleState& s) const;

  [[nodiscard]] UpperController upper_controller() const { return upper_; }

 private:
  void longitudinal_demand(MotionState& state, const VehicleState& s, double ts_s, const AllocationFeedback& fb,
                           MotionDemandOut& d) const;
  VehicleParams vehicle_;
  Maneuver maneuver_;
  MotionParams params_;
  ReferenceModel reference_;
  UpperController upper_;
  LqrDyc lqr_;
};

}  // namespace ev4wd

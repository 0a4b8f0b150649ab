#include "control/motion.hpp"

#include <algorithm>
#include <cmath>

#include "model/tire.hpp"

namespace ev4wd {

ReferenceModel::ReferenceModel(const VehicleParams& p, double mu) : l_(p.wheelbase_m()) {
  (void)mu;  // PAC2002 with lambda_mu keeps the initial slope: the linear model does not change with mu
  const MagicFormulaTire tire(p.tire);
  cf_ = tire.cornering_stiffness_n_rad(p.static_load_n(0)) + tire.cornering_stiffness_n_rad(p.static_load_n(1));
  cr_ = tire.cornering_stiffness_n_rad(p.static_load_n(2)) + tire.cornering_stiffness_n_rad(p.static_load_n(3));
  k_us_ = p.mass_kg * (p.lr_m / cf_ - p.lf_m / cr_) / l_;
}

double ReferenceModel::steady_state_yaw_rate(double vx_m_s, double steer_rad) const {
  return vx_m_s * steer_rad / (l_ + k_us_ * vx_m_s * vx_m_s);
}

LqrDycParams lqr_dyc_params(const VehicleParams& vehicle) {
  LqrDycParams p;
  p.mass_kg = vehicle.mass_kg;
  p.lf_m = vehicle.lf_m;
  p.lr_m = vehicle.lr_m;
  p.yaw_inertia_kg_m2 = vehicle.iz_kg_m2;
  p.cog_height_m = vehicle.cg_height_m;
  return p;
}

MotionController::MotionController(const VehicleParams& vehicle, const Maneuver& maneuver, const MotionParams& params)
    : vehicle_(vehicle),
      maneuver_(maneuver),
      params_(params),
      reference_(vehicle, maneuver.mu),
      upper_(params.upper_controller.value_or(maneuver.upper_controller)),
      lqr_(lqr_dyc_params(vehicle)) {}

double MotionController::driver_steer_rad(double t_s, const VehicleState& s) const {
  double delta = 0.0;
  if (maneuver_.path) {
    // Pure-pursuit driver with preview: aim at the path point one preview distance ahead.
    const double ld = std::max(std::abs(s.vx_m_s) * maneuver_.preview_time_s, 2.0);
    const double xt = s.x_m + ld;
    const double yt = maneuver_.path->y_m(xt);
    const double dx = (xt - s.x_m) * std::cos(s.yaw_rad) + (yt - s.y_m) * std::sin(s.yaw_rad);
    const double dy = -(xt - s.x_m) * std::sin(s.yaw_rad) + (yt - s.y_m) * std::cos(s.yaw_rad);
    const double dist2 = dx * dx + dy * dy;
    delta = std::atan(2.0 * vehicle_.wheelbase_m() * dy / dist2);
  } else if (!maneuver_.steering_wheel_rad.empty()) {
    delta = maneuver_.steering_wheel_rad.value(t_s) / vehicle_.steering_ratio;
  }
  return std::clamp(delta, -params_.max_road_wheel_rad, params_.max_road_wheel_rad);
}

MotionDemandOut MotionController::step(MotionState& state, double t_s, const VehicleState& s, double ts_s) const {
  return step(state, t_s, s, ts_s, AllocationFeedback{});
}

MotionDemandOut MotionController::step(MotionState& state, double t_s, const VehicleState& s, double ts_s,
                                       const AllocationFeedback& fb) const {
  MotionDemandOut d;
  d.vx_ref_m_s = maneuver_.speed_m_s.value(t_s);
  d.ax_ref_m_s2 = maneuver_.speed_m_s.slope(t_s);
  d.steer_rad = driver_steer_rad(t_s, s);
  d.steering_wheel_rad = d.steer_rad * vehicle_.steering_ratio;

  if (upper_ == UpperController::kLqrDyc) {
    // Seed 001 Section 3.2: the LQR tracks its own reference (eqs. 11-12) and outputs dM (eq. 14).
    LqrDycInput li;
    li.vx_m_s = s.vx_m_s;
    li.sideslip_rad = std::abs(s.vx_m_s) > 0.1 ? std::atan2(s.vy_m_s, s.vx_m_s) : 0.0;
    li.yaw_rate_rad_s = s.yaw_rate_rad_s;
    li.steer_rad = d.steer_rad;
    li.mu = maneuver_.mu;
    li.ax_m_s2 = s.ax_m_s2;
    const LqrDycOutput lo = lqr_.step(li, state.lqr_schedule);
    state.yaw_rate_ref_rad_s = lo.active ? lo.ref_yaw_rate_rad_s : 0.0;
    d.yaw_rate_ref_rad_s = state.yaw_rate_ref_rad_s;
    d.mz_nm = params_.yaw_control ? lo.yaw_moment_nm : 0.0;
    d.mz_unsaturated_nm = params_.yaw_control ? lo.yaw_moment_unsaturated_nm : 0.0;
    longitudinal_demand(state, s, ts_s, fb, d);
    return d;
  }

  // Reference model: 2-DOF steady-state gain through a first-order lag.
  const double r_ss = reference_.steady_state_yaw_rate(s.vx_m_s, d.steer_rad);
  const double blend = ts_s / (params_.yaw_rate_ref_time_constant_s + ts_s);
  const double r_prev = state.yaw_rate_ref_rad_s;
  state.yaw_rate_ref_rad_s += blend * (r_ss - state.yaw_rate_ref_rad_s);
  d.yaw_rate_ref_rad_s = state.yaw_rate_ref_rad_s;
  const double r_dot_ref = (state.yaw_rate_ref_rad_s - r_prev) / ts_s;

  longitudinal_demand(state, s, ts_s, fb, d);
  const double e_r = d.yaw_rate_ref_rad_s - s.yaw_rate_rad_s;
  d.mz_nm = params_.yaw_control ? vehicle_.iz_kg_m2 * (r_dot_ref + params_.yaw_kp_1_s * e_r) : 0.0;
  d.mz_unsaturated_nm = d.mz_nm;
  return d;
}

void MotionController::longitudinal_demand(MotionState& state, const VehicleState& s, double ts_s,
                                           const AllocationFeedback& fb, MotionDemandOut& d) const {
  // Reference governor (docs/faults.md): the PI below asks Fx = m_eff (a_ref + kp e_v + ki int e_v) + resistances.
  // When the degraded allocator could not give u = fx_unallocated of the last step's Fx, the reference is lowered
  // by delta += u / (m_eff kp), which takes u off the next demand (at most governor_max_rate_m_s2 ts per step: a
  // burst of late ticks must not stop the vehicle's acceleration), and the integrator holds (conditional
  // integration: no wind-up on an error the wheels cannot close). Otherwise delta returns to 0 at no more than
  // governor_recovery_m_s2, so the reference rejoins the profile without a step. delta = 0: the plain controller.
  const double m_eff = vehicle_.effective_mass_kg();
  if (fb.govern && std::isfinite(fb.fx_unallocated_n)) {
    // Bounded twice: by governor_max_offset_m_s, and so that the governed reference never passes the measured
    // speed by more than 1 m/s (a late or repeated status must not push the reference beyond the vehicle).
    const double e_profile = d.vx_ref_m_s - s.vx_m_s;
    const double hi = std::min(params_.governor_max_offset_m_s, std::max(0.0, e_profile) + 1.0);
    const double lo = std::max(-params_.governor_max_offset_m_s, std::min(0.0, e_profile) - 1.0);
    const double max_step = params_.governor_max_rate_m_s2 * ts_s;
    const double correction = std::clamp(fb.fx_unallocated_n / (m_eff * params_.speed_kp_1_s), -max_step, max_step);
    state.speed_ref_offset_m_s = std::clamp(state.speed_ref_offset_m_s + correction, lo, hi);
  } else if (state.speed_ref_offset_m_s != 0.0) {
    const double step = params_.governor_recovery_m_s2 * ts_s;
    state.speed_ref_offset_m_s = state.speed_ref_offset_m_s > 0.0 ? std::max(0.0, state.speed_ref_offset_m_s - step)
                                                                  : std::min(0.0, state.speed_ref_offset_m_s + step);
  }
  d.vx_ref_governed_m_s = d.vx_ref_m_s;
  if (state.speed_ref_offset_m_s != 0.0) {
    d.vx_ref_governed_m_s = d.vx_ref_m_s - state.speed_ref_offset_m_s;
  }
  // Vehicle dynamics controller: speed.
  const double e_v = d.vx_ref_governed_m_s - s.vx_m_s;
  if (!fb.govern) {
    state.speed_error_integral_m_s = std::clamp(state.speed_error_integral_m_s + e_v * ts_s,
                                                -params_.speed_integral_limit_m_s, params_.speed_integral_limit_m_s);
  }
  const double drag = 0.5 * vehicle_.air_density_kg_m3 * vehicle_.drag_coefficient * vehicle_.frontal_area_m2 *
                      s.vx_m_s * std::abs(s.vx_m_s);
  const double rolling = vehicle_.rolling_coefficient * vehicle_.mass_kg * kGravity_m_s2 *
                         smooth_sign(std::max(s.vx_m_s, d.vx_ref_m_s), 0.05);
  d.fx_total_n =
      m_eff * (d.ax_ref_m_s2 + params_.speed_kp_1_s * e_v + params_.speed_ki_1_s2 * state.speed_error_integral_m_s) +
      drag + rolling;
  if (d.vx_ref_m_s <= 0.0 && s.vx_m_s < 0.05) {
    // Standing still with a zero reference: hold, do not creep backwards against rolling resistance.
    d.fx_total_n = m_eff * params_.speed_kp_1_s * e_v;
    state.speed_error_integral_m_s = 0.0;
  }
}

}  // namespace ev4wd

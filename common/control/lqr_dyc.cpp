#include "control/lqr_dyc.hpp"

#include <algorithm>
#include <cmath>

namespace ev4wd {

BicycleModel LqrDyc::model(double vx_m_s, double mu, double ax_m_s2) const {
  const LqrDycParams& p = params_;
  BicycleModel out;
  const double wheelbase = p.lf_m + p.lr_m;
  const double m = p.mass_kg;
  // Eq. 4 (rear numerator with lf: see the header).
  const double front_static = m * kGravity_m_s2 * p.lr_m / (2.0 * wheelbase);
  const double rear_static = m * kGravity_m_s2 * p.lf_m / (2.0 * wheelbase);
  const double transfer = m * ax_m_s2 * p.cog_height_m / (2.0 * wheelbase);
  out.front_load_n = std::max(front_static - transfer, p.min_load_fraction * front_static);
  out.rear_load_n = std::max(rear_static + transfer, p.min_load_fraction * rear_static);
  // Eq. 3.
  const double cf = mu * p.front_cornering_stiffness0_n_rad * out.front_load_n / p.front_nominal_load_n;
  const double cr = mu * p.rear_cornering_stiffness0_n_rad * out.rear_load_n / p.rear_nominal_load_n;
  out.front_cornering_stiffness_n_rad = cf;
  out.rear_cornering_stiffness_n_rad = cr;
  // Eq. 2.
  const double vx = std::max(vx_m_s, p.min_speed_m_s);
  const double iz = p.yaw_inertia_kg_m2;
  const double lf = p.lf_m;
  const double lr = p.lr_m;
  out.a(0, 0) = -2.0 * (cf + cr) / (m * vx);
  out.a(0, 1) = -2.0 * (lf * cf - lr * cr) / (m * vx * vx) - 1.0;
  out.a(1, 0) = -2.0 * (lf * cf - lr * cr) / iz;
  out.a(1, 1) = -2.0 * (lf * lf * cf + lr * lr * cr) / (iz * vx);
  out.b << 0.0, 1.0 / iz;
  out.d << 2.0 * cf / (m * vx), 2.0 * lf * cf / iz;
  out.understeer_gradient_s2_m2 =
      (cf > 0.0 && cr > 0.0) ? m * (lr / cf - lf / cr) / (2.0 * wheelbase * wheelbase) : 0.0;
  return out;
}

double LqrDyc::reference_yaw_rate_rad_s(const BicycleModel& m, double vx_m_s, double mu, double steer_rad) const {
  const double vx = std::max(vx_m_s, params_.min_speed_m_s);
  const double wheelbase = params_.lf_m + params_.lr_m;
  const double denom = wheelbase * (1.0 + m.understeer_gradient_s2_m2 * vx * vx);
  // A strongly oversteering model (1 + K vx^2 <= 0) has no steady state: only the friction limit remains.
  const double limit = params_.yaw_rate_limit_factor * mu * kGravity_m_s2 / vx;
  const double linear = denom > 0.0 ? vx * steer_rad / denom : std::copysign(limit, steer_rad);
  return std::clamp(linear, -limit, limit);
}

LqrGainSchedule LqrDyc::compute_gains(double vx_m_s, double mu, double ax_m_s2) const {
  LqrGainSchedule s;
  const BicycleModel m = model(vx_m_s, mu, ax_m_s2);
  Eigen::Matrix2d q = Eigen::Matrix2d::Zero();
  q(0, 0) = params_.q_sideslip;
  q(1, 1) = params_.q_yaw_rate;
  const Care2Result care = solve_care_2x2(m.a, m.b, q, params_.r_yaw_moment);
  s.valid = care.ok;
  s.vx_m_s = vx_m_s;
  s.mu = mu;
  s.ax_m_s2 = ax_m_s2;
  s.k = care.k;
  s.riccati_residual = care.residual_norm;
  return s;
}

bool LqrDyc::needs_reschedule(const LqrGainSchedule& s, const LqrDycInput& in) const {
  return !s.valid || std::abs(in.vx_m_s - s.vx_m_s) > params_.reschedule_speed_m_s ||
         std::abs(in.mu - s.mu) > params_.reschedule_mu ||
         std::abs(in.ax_m_s2 - s.ax_m_s2) > params_.reschedule_ax_m_s2;
}

LqrDycOutput LqrDyc::step(const LqrDycInput& in, LqrGainSchedule& schedule) const {
  LqrDycOutput out;
  if (!all_finite(in.vx_m_s, in.sideslip_rad, in.yaw_rate_rad_s, in.steer_rad, in.mu, in.ax_m_s2) ||
      in.vx_m_s < params_.min_speed_m_s || !(in.mu > 0.0)) {
    return out;
  }
  const BicycleModel m = model(in.vx_m_s, in.mu, in.ax_m_s2);
  out.ref_sideslip_rad = 0.0;
  out.ref_yaw_rate_rad_s = reference_yaw_rate_rad_s(m, in.vx_m_s, in.mu, in.steer_rad);
  if (needs_reschedule(schedule, in)) {
    const int solves = schedule.solves;
    const LqrGainSchedule fresh = compute_gains(in.vx_m_s, in.mu, in.ax_m_s2);
    if (fresh.valid) {
      schedule = fresh;
    }
    schedule.solves = solves + 1;
  }
  if (!schedule.valid) return out;
  const Eigen::Vector2d e(in.sideslip_rad - out.ref_sideslip_rad, in.yaw_rate_rad_s - out.ref_yaw_rate_rad_s);
  if (params_.use_feedforward) {
    out.feedforward_nm = -params_.yaw_inertia_kg_m2 * (m.a(1, 1) * out.ref_yaw_rate_rad_s + m.d[1] * in.steer_rad);
  }
  out.yaw_moment_unsaturated_nm = out.feedforward_nm - schedule.k.dot(e);
  const double lim = params_.yaw_moment_limit_nm;
  out.yaw_moment_nm = std::clamp(out.yaw_moment_unsaturated_nm, -lim, lim);
  out.unallocated_yaw_moment_nm = out.yaw_moment_unsaturated_nm - out.yaw_moment_nm;
  out.saturated = out.unallocated_yaw_moment_nm != 0.0;
  out.active = true;
  return out;
}

}  // namespace ev4wd

#include "estimation/slip_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace ev4wd {

PerWheel<double> wheel_centre_vx(const SlipEstimatorParams& p, double vx_m_s, double vy_m_s, double yaw_rate_rad_s,
                                 double steer_rad) {
  const double half = 0.5 * p.track_m * yaw_rate_rad_s;
  const double c = std::cos(steer_rad);
  const double s = std::sin(steer_rad);
  const double lateral_front = vy_m_s + p.lf_m * yaw_rate_rad_s;
  return {(vx_m_s - half) * c + lateral_front * s, (vx_m_s + half) * c + lateral_front * s, vx_m_s - half,
          vx_m_s + half};
}

SlipRatio slip_ratio(double omega_rad_s, double vx_centre_m_s, double wheel_radius_m, double min_speed_m_s) {
  SlipRatio out;
  double denom = vx_centre_m_s;
  if (std::abs(denom) < min_speed_m_s) {
    denom = vx_centre_m_s < 0.0 ? -min_speed_m_s : min_speed_m_s;
    out.low_speed = true;
  }
  out.slip = (omega_rad_s * wheel_radius_m - vx_centre_m_s) / denom;
  return out;
}

void ffrls_update(double z, double phi, double forgetting_factor, double covariance_max, double& theta,
                  double& covariance) {
  const double gain = covariance * phi / (forgetting_factor + phi * covariance * phi);
  covariance = std::min((1.0 - gain * phi) * covariance / forgetting_factor, covariance_max);
  theta += gain * (z - phi * theta);
}

SlipEstimatorState SlipEstimator::initial_state() const {
  SlipEstimatorState s;
  for (SlipWheelState& w : s.wheel) {
    w.stiffness_n = params_.initial_stiffness_n;
    w.covariance = params_.initial_covariance;
  }
  return s;
}

SlipEstimatorOutput SlipEstimator::step(const SlipEstimatorInput& in, double dt_s, SlipEstimatorState& state) const {
  const SlipEstimatorParams& p = params_;
  SlipEstimatorOutput out;
  const PerWheel<double> v = wheel_centre_vx(p, in.vx_m_s, in.vy_m_s, in.yaw_rate_rad_s, in.steer_rad);
  const double eps = p.force_filter_time_constant_s;
  const double blend = eps > 0.0 ? 1.0 - std::exp(-dt_s / eps) : 1.0;  // exact ZOH of 1/(eps s + 1)
  for (std::size_t i = 0; i < kWheels; ++i) {
    SlipWheelState& ws = state.wheel[i];
    SlipWheelEstimate& est = out.wheel[i];
    est.vx_centre_m_s = v[i];
    const SlipRatio sr = slip_ratio(in.omega_rad_s[i], v[i], p.wheel_radius_m, p.min_speed_m_s);
    est.slip = sr.slip;
    est.low_speed = sr.low_speed;
    const double drive_force_n = in.torque_nm[i] / p.wheel_radius_m;
    double omega_lag_prev = ws.omega_lag_rad_s;
    if (!ws.initialised) {  // start the filters at their steady state for this sample
      omega_lag_prev = in.omega_rad_s[i];
      ws.force_lag_n = drive_force_n;
      ws.omega_lag_rad_s = in.omega_rad_s[i];
      ws.slip_lag = sr.slip;
      ws.initialised = true;
    } else {
      ws.force_lag_n += blend * (drive_force_n - ws.force_lag_n);
      ws.omega_lag_rad_s += blend * (in.omega_rad_s[i] - ws.omega_lag_rad_s);
      ws.slip_lag += blend * (sr.slip - ws.slip_lag);
    }
    // Eq. 16: lag(T/R) - (J/R) s/(eps s+1) w. s/(eps s+1) w = d/dt lag(w), taken as the mean slope of the lagged
    // speed over the sample (exact for a speed ramp; (w - lag(w)) / eps on samples would be biased by O(dt/eps)).
    const double inertial_n =
        dt_s > 0.0 ? p.wheel_inertia_kg_m2 / p.wheel_radius_m * (ws.omega_lag_rad_s - omega_lag_prev) / dt_s : 0.0;
    est.force_n = ws.force_lag_n - inertial_n;
    const double phi = p.filter_regressor ? ws.slip_lag : sr.slip;
    est.in_dead_zone = std::abs(phi) <= p.slip_dead_zone;
    if (!est.in_dead_zone && !est.low_speed && std::isfinite(est.force_n) && std::isfinite(phi)) {
      ffrls_update(est.force_n, phi, p.forgetting_factor, p.covariance_max, ws.stiffness_n, ws.covariance);
      ws.stiffness_n = std::clamp(ws.stiffness_n, p.stiffness_min_n, p.stiffness_max_n);
      est.updated = true;
    }
    est.stiffness_n = ws.stiffness_n;
  }
  return out;
}

}  // namespace ev4wd

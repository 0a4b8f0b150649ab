#include "model/vehicle.hpp"

#include <algorithm>
#include <cmath>

namespace ev4wd {

VehiclePlant::VehiclePlant(const VehicleParams& p) : p_(p), tire_(p.tire) {}

VehicleState VehiclePlant::rolling_state(double vx_m_s) const {
  VehicleState s;
  s.vx_m_s = vx_m_s;
  for (double& w : s.omega_rad_s) {
    w = vx_m_s / p_.wheel_radius_m;
  }
  return s;
}

double VehiclePlant::drag_force_n(double vx_m_s) const {
  return 0.5 * p_.air_density_kg_m3 * p_.drag_coefficient * p_.frontal_area_m2 * vx_m_s * std::abs(vx_m_s);
}

PerWheel<double> VehiclePlant::vertical_loads_n(double ax_m_s2, double ay_m_s2) const {
  // Quasi-static transfer: longitudinal m ax h / L between the axles; lateral m_axle ay h / d per axle, with the
  // axle's share of the mass (roll-stiffness distribution proportional to the static axle loads).
  const double l = p_.wheelbase_m();
  const double dfz_long = p_.mass_kg * ax_m_s2 * p_.cg_height_m / l;
  PerWheel<double> fz{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double axle_share = is_front(w) ? p_.lr_m / l : p_.lf_m / l;
    const double dfz_lat = axle_share * p_.mass_kg * ay_m_s2 * p_.cg_height_m / p_.track_m;
    const double f = p_.static_load_n(w) + (is_front(w) ? -0.5 : 0.5) * dfz_long + (is_left(w) ? -dfz_lat : dfz_lat);
    fz[w] = std::max(f, 0.0);
  }
  return fz;
}

WheelContact VehiclePlant::contact(const VehicleState& s, double steer_rad, double mu) const {
  WheelContact c;
  c.fz_n = vertical_loads_n(s.ax_m_s2, s.ay_m_s2);
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double delta = is_front(w) ? steer_rad : 0.0;
    // Wheel-centre velocity in the body frame, then in the wheel frame.
    const double vxb = s.vx_m_s - s.yaw_rate_rad_s * p_.wheel_y_m(w);
    const double vyb = s.vy_m_s + s.yaw_rate_rad_s * p_.wheel_x_m(w);
    const double cd = std::cos(delta);
    const double sd = std::sin(delta);
    c.v_long_m_s[w] = vxb * cd + vyb * sd;
    c.v_lat_m_s[w] = -vxb * sd + vyb * cd;
    const double vref = std::max(std::abs(c.v_long_m_s[w]), p_.low_speed_slip_floor_m_s);
    c.kappa[w] = (p_.wheel_radius_m * s.omega_rad_s[w] - c.v_long_m_s[w]) / vref;
    c.alpha_rad[w] = std::atan(c.v_lat_m_s[w] / vref);
    const TireForces f = tire_.forces(c.kappa[w], c.alpha_rad[w], c.fz_n[w], mu);
    c.fx_n[w] = f.fx_n;
    c.fy_n[w] = f.fy_n;
  }
  return c;
}

double VehiclePlant::kinetic_energy_j(const VehicleState& s) const {
  double e = 0.5 * p_.mass_kg * (s.vx_m_s * s.vx_m_s + s.vy_m_s * s.vy_m_s) +
             0.5 * p_.iz_kg_m2 * s.yaw_rate_rad_s * s.yaw_rate_rad_s;
  for (double w : s.omega_rad_s) {
    e += 0.5 * p_.wheel_inertia_kg_m2 * w * w;
  }
  return e;
}

VehicleStepResult VehiclePlant::step(const VehicleState& s, const VehicleInput& in, double ts_s) const {
  VehicleStepResult res;
  WheelContact& c = res.contact;
  c = contact(s, in.steer_rad, in.mu);
  const double r_w = p_.wheel_radius_m;
  const double j_w = p_.wheel_inertia_kg_m2;
  VehicleState n = s;

  // Wheel spin, seed 000 eq. 5, J dw/dt = T - R Fx - M_roll, by a linearly implicit Euler step in w: the tire
  // force is linearised in w through dFx/dkappa * R / v_ref (slope clamped >= 0 so the step stays stable).
  PerWheel<double> m_roll{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double vref = std::max(std::abs(c.v_long_m_s[w]), p_.low_speed_slip_floor_m_s);
    const double gx = std::abs(tire_.pure_longitudinal_n(c.kappa[w], c.fz_n[w], in.mu)) > 1e-9
                          ? c.fx_n[w] / tire_.pure_longitudinal_n(c.kappa[w], c.fz_n[w], in.mu)
                          : 1.0;
    const double dfx_dkappa = std::max(0.0, gx * tire_.pure_longitudinal_slope_n(c.kappa[w], c.fz_n[w], in.mu));
    const double dfx_domega = dfx_dkappa * r_w / vref;
    // Rolling resistance as a wheel torque f_r Fz R, sign smoothed over 0.05 m/s of rim speed.
    m_roll[w] = p_.rolling_coefficient * c.fz_n[w] * r_w * smooth_sign(s.omega_rad_s[w] * r_w, 0.05);
    const double net = in.torque_nm[w] - r_w * c.fx_n[w] - m_roll[w];
    const double domega = ts_s * net / (j_w + ts_s * r_w * dfx_domega);
    n.omega_rad_s[w] = s.omega_rad_s[w] + domega;
    c.fx_n[w] += dfx_domega * domega;  // the force actually applied over the step, to wheel and chassis alike
  }

  // Chassis, seed 000 eq. 1 with the full steering trigonometry, explicit Euler.
  double fxb = 0.0;
  double fyb = 0.0;
  double mz = 0.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double delta = is_front(w) ? in.steer_rad : 0.0;
    const double cd = std::cos(delta);
    const double sd = std::sin(delta);
    const double fx_body = c.fx_n[w] * cd - c.fy_n[w] * sd;
    const double fy_body = c.fx_n[w] * sd + c.fy_n[w] * cd;
    fxb += fx_body;
    fyb += fy_body;
    mz += p_.wheel_x_m(w) * fy_body - p_.wheel_y_m(w) * fx_body;
  }
  const double f_drag = drag_force_n(s.vx_m_s);
  const double ax = (fxb - f_drag) / p_.mass_kg;  // = dvx/dt - vy r
  const double ay = fyb / p_.mass_kg;             // = dvy/dt + vx r
  n.vx_m_s = s.vx_m_s + ts_s * (ax + s.vy_m_s * s.yaw_rate_rad_s);
  n.vy_m_s = s.vy_m_s + ts_s * (ay - s.vx_m_s * s.yaw_rate_rad_s);
  n.yaw_rate_rad_s = s.yaw_rate_rad_s + ts_s * mz / p_.iz_kg_m2;
  const double vx_mid = 0.5 * (s.vx_m_s + n.vx_m_s);
  const double vy_mid = 0.5 * (s.vy_m_s + n.vy_m_s);
  const double r_mid = 0.5 * (s.yaw_rate_rad_s + n.yaw_rate_rad_s);
  n.yaw_rad = s.yaw_rad + ts_s * r_mid;
  const double yaw_mid = 0.5 * (s.yaw_rad + n.yaw_rad);
  n.x_m = s.x_m + ts_s * (vx_mid * std::cos(yaw_mid) - vy_mid * std::sin(yaw_mid));
  n.y_m = s.y_m + ts_s * (vx_mid * std::sin(yaw_mid) + vy_mid * std::cos(yaw_mid));
  // Load transfer follows the accelerations through a first-order lag.
  const double blend = ts_s / (p_.load_transfer_time_constant_s + ts_s);
  n.ax_m_s2 = s.ax_m_s2 + blend * (ax - s.ax_m_s2);
  n.ay_m_s2 = s.ay_m_s2 + blend * (ay - s.ay_m_s2);

  // Energy terms with the applied forces and mid-step velocities.
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double delta = is_front(w) ? in.steer_rad : 0.0;
    const double vxb = vx_mid - r_mid * p_.wheel_y_m(w);
    const double vyb = vy_mid + r_mid * p_.wheel_x_m(w);
    const double v_long = vxb * std::cos(delta) + vyb * std::sin(delta);
    const double v_lat = -vxb * std::sin(delta) + vyb * std::cos(delta);
    const double omega_mid = 0.5 * (s.omega_rad_s[w] + n.omega_rad_s[w]);
    res.e_drive_j += ts_s * in.torque_nm[w] * omega_mid;
    res.e_slip_long_j += ts_s * c.fx_n[w] * (r_w * omega_mid - v_long);
    res.e_slip_lat_j += -ts_s * c.fy_n[w] * v_lat;
    res.e_rolling_j += ts_s * m_roll[w] * omega_mid;
  }
  res.e_drag_j = ts_s * f_drag * vx_mid;
  res.next = n;
  return res;
}

}  // namespace ev4wd

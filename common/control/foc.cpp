#include "control/foc.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "model/expm.hpp"

namespace ev4wd {

bool clamp_to_circle(double& u_d, double& u_q, double u_max) {
  const double mag = std::hypot(u_d, u_q);
  if (mag <= u_max || mag <= 0.0) {
    return false;
  }
  const double s = u_max / mag;
  u_d *= s;
  u_q *= s;
  return true;
}

FocController::FocController(const DriveParams& drive, const FocParams& params)
    : circuit_(drive.motor, drive.inverter), params_(params) {}

double FocController::loss_minimising_i_dt(double i_qt_a, double omega_m_rad_s) const {
  const MotorParams& m = circuit_.motor();
  const double w = m.pole_pairs * omega_m_rad_s;
  const double rf = circuit_.iron_resistance_ohm(w);
  const double r = circuit_.circuit_resistance_ohm();
  // d/d i_dt of 1.5 R |i|^2 + 1.5 |v_m|^2 / Rf at fixed i_qt, with v_dm = -w Lq i_qt, v_qm = w (Ld i_dt + psi_f).
  const double num = r * w * (m.lq_h - m.ld_h) * i_qt_a / rf - r * w * w * m.ld_h * m.psi_f_wb / (rf * rf) -
                     w * w * m.ld_h * m.psi_f_wb / rf;
  const double den = r + r * w * w * m.ld_h * m.ld_h / (rf * rf) + w * w * m.ld_h * m.ld_h / rf;
  return std::clamp(num / den, -0.5 * m.i_max_a, 0.0);
}

CurrentReference FocController::reference(double torque_nm, double omega_m_rad_s) const {
  const MotorParams& m = circuit_.motor();
  const TorqueLimits lim = circuit_.torque_limits(omega_m_rad_s);
  CurrentReference ref;
  ref.torque_nm = std::clamp(torque_nm, lim.min_nm, lim.max_nm);
  const double kt0 = 1.5 * m.pole_pairs * m.psi_f_wb;
  double i_qt = ref.torque_nm / kt0;
  double i_dt = 0.0;
  if (params_.d_axis == DAxisPolicy::kLossMinimising) {
    i_dt = loss_minimising_i_dt(i_qt, omega_m_rad_s);
  }
  // Reluctance torque when Ld != Lq: T = 1.5 pn (psi_f + (Ld - Lq) i_dt) i_qt.
  i_qt = ref.torque_nm / (1.5 * m.pole_pairs * (m.psi_f_wb + (m.ld_h - m.lq_h) * i_dt));
  PmsmOperatingPoint ss = circuit_.steady_state(i_dt, i_qt, omega_m_rad_s);
  const double i_mag = std::hypot(ss.i_d_a, ss.i_q_a);
  if (i_dt != 0.0 && (i_mag > m.i_max_a || std::hypot(ss.u_d_v, ss.u_q_v) > circuit_.inverter().u_max_v())) {
    i_dt = 0.0;  // the loss-minimising point does not fit the limits: fall back to i_dt = 0
    i_qt = ref.torque_nm / kt0;
    ss = circuit_.steady_state(i_dt, i_qt, omega_m_rad_s);
  }
  ref.i_dt_a = i_dt;
  ref.i_qt_a = i_qt;
  ref.i_d_a = ss.i_d_a;
  ref.i_q_a = ss.i_q_a;
  ref.u_d_ff_v = ss.u_d_v;
  ref.u_q_ff_v = ss.u_q_v;
  return ref;
}

VoltageCommand FocController::step(FocState& state, double torque_nm, double i_d_meas_a, double i_q_meas_a,
                                   double omega_m_rad_s) const {
  const CurrentReference ref = reference(torque_nm, omega_m_rad_s);
  const double w = circuit_.motor().pole_pairs * omega_m_rad_s;
  const double rf = circuit_.iron_resistance_ohm(w);
  const double r = circuit_.circuit_resistance_ohm();
  // Magnetising currents from the stator currents and the last voltage: i_x = i_xt + (u_x - R i_xt) / (Rf + R).
  const Eigen::Vector2d x((i_d_meas_a * (rf + r) - state.u_d_prev_v) / rf,
                          (i_q_meas_a * (rf + r) - state.u_q_prev_v) / rf);
  const Eigen::Vector2d e(ref.i_dt_a - x(0), ref.i_qt_a - x(1));
  const double band = params_.integrate_band_fraction * circuit_.motor().i_max_a;
  const bool in_band = std::abs(e(0)) < band && std::abs(e(1)) < band;
  const Eigen::Vector2d target =
      x + params_.approach_fraction * e + Eigen::Vector2d(state.integral_d_a, state.integral_q_a);
  // Exact ZOH model of the drive at this speed: x+ = A x + B u + c.
  Eigen::Matrix2d f;
  Eigen::Matrix2d g;
  Eigen::Vector2d h;
  circuit_.linear_model(w, f, g, h);
  Eigen::Matrix2d a;
  Eigen::Matrix2d psi;
  zoh_2x2(f, params_.ts_s, a, psi);
  const Eigen::Matrix2d b = psi * g;
  const Eigen::Vector2d u = b.partialPivLu().solve(target - a * x - psi * h);
  VoltageCommand cmd;
  cmd.u_d_v = u(0);
  cmd.u_q_v = u(1);
  cmd.voltage_limited = clamp_to_circle(cmd.u_d_v, cmd.u_q_v, circuit_.inverter().u_max_v());
  if (!cmd.voltage_limited && in_band) {
    state.integral_d_a += params_.ki_fraction * e(0);
    state.integral_q_a += params_.ki_fraction * e(1);
  }
  state.u_d_prev_v = cmd.u_d_v;
  state.u_q_prev_v = cmd.u_q_v;
  return cmd;
}

}  // namespace ev4wd

#include "model/pmsm.hpp"

#include <algorithm>
#include <cmath>

#include "model/expm.hpp"

namespace ev4wd {

double InverterParams::u_max_v() const {
  return vdc_v / std::sqrt(3.0);
}

PmsmCircuit::PmsmCircuit(const MotorParams& motor, const InverterParams& inverter)
    : motor_(motor), inverter_(inverter) {}

double PmsmCircuit::iron_resistance_ohm(double omega_e_rad_s) const {
  const double w = std::max(std::abs(omega_e_rad_s), motor_.iron_omega_e_floor_rad_s);
  return 1.0 / (motor_.ke_s + motor_.kh_s_rad_s / w);
}

void PmsmCircuit::linear_model(double omega_e_rad_s, Mat2& f, Mat2& g, Vec2& h) const {
  // v_xm = (u_x - R i_xt) / (1 + R / Rf)  (models.md, eliminating the iron-loss currents)
  const double r = circuit_resistance_ohm();
  const double k = 1.0 / (1.0 + r / iron_resistance_ohm(omega_e_rad_s));
  const double ld = motor_.ld_h;
  const double lq = motor_.lq_h;
  const double w = omega_e_rad_s;
  // Ld di_dt/dt = v_dm + w Lq i_qt ;  Lq di_qt/dt = v_qm - w (Ld i_dt + psi_f)
  f << -k * r / ld, w * lq / ld, -w * ld / lq, -k * r / lq;
  g << k / ld, 0.0, 0.0, k / lq;
  h << 0.0, -w * motor_.psi_f_wb / lq;
}

double PmsmCircuit::torque_nm(const PmsmState& x) const {
  return 1.5 * motor_.pole_pairs * (motor_.psi_f_wb + (motor_.ld_h - motor_.lq_h) * x.i_dt_a) * x.i_qt_a;
}

double PmsmCircuit::magnetic_energy_j(const PmsmState& x) const {
  return 0.75 * (motor_.ld_h * x.i_dt_a * x.i_dt_a + motor_.lq_h * x.i_qt_a * x.i_qt_a);
}

PmsmOperatingPoint PmsmCircuit::evaluate(const PmsmState& x, double u_d_v, double u_q_v, double omega_m_rad_s) const {
  const double w = motor_.pole_pairs * omega_m_rad_s;
  const double rf = iron_resistance_ohm(w);
  const double r = circuit_resistance_ohm();
  PmsmOperatingPoint op;
  op.u_d_v = u_d_v;
  op.u_q_v = u_q_v;
  op.v_dm_v = (u_d_v - r * x.i_dt_a) / (1.0 + r / rf);
  op.v_qm_v = (u_q_v - r * x.i_qt_a) / (1.0 + r / rf);
  op.i_d_a = x.i_dt_a + op.v_dm_v / rf;
  op.i_q_a = x.i_qt_a + op.v_qm_v / rf;
  op.di_dt_dt = (op.v_dm_v + w * motor_.lq_h * x.i_qt_a) / motor_.ld_h;
  op.di_qt_dt = (op.v_qm_v - w * (motor_.ld_h * x.i_dt_a + motor_.psi_f_wb)) / motor_.lq_h;
  op.torque_nm = torque_nm(x);
  const double i2 = op.i_d_a * op.i_d_a + op.i_q_a * op.i_q_a;
  op.p_in_w = 1.5 * (u_d_v * op.i_d_a + u_q_v * op.i_q_a);
  op.p_copper_w = 1.5 * motor_.rs_ohm * i2;
  op.p_series_w = 1.5 * inverter_.series_r_ohm * i2;
  op.p_iron_w = 1.5 * (op.v_dm_v * op.v_dm_v + op.v_qm_v * op.v_qm_v) / rf;
  op.p_mech_w = op.torque_nm * omega_m_rad_s;
  op.p_magnetic_w = 1.5 * (motor_.ld_h * x.i_dt_a * op.di_dt_dt + motor_.lq_h * x.i_qt_a * op.di_qt_dt);
  if (!inverter_.losses.lossless()) {
    const InverterLossBreakdown loss =
        inverter_loss_dq(inverter_.losses, inverter_.vdc_v, op.i_d_a, op.i_q_a, u_d_v, u_q_v);
    op.p_inverter_w = loss.total_w();
    op.inverter_refused = loss.refused;
  }
  return op;
}

PmsmStepResult PmsmCircuit::step(const PmsmState& x, double u_d_v, double u_q_v, double omega_m_rad_s,
                                 double ts_s) const {
  const double w = motor_.pole_pairs * omega_m_rad_s;
  Mat2 f;
  Mat2 g;
  Vec2 h;
  linear_model(w, f, g, h);
  // Constant input over the step: the constant forcing c = G u + h as one input column, half a step at a time.
  Mat2 a_half;
  Mat2 psi_half;
  zoh_2x2(f, 0.5 * ts_s, a_half, psi_half);
  const Vec2 b_half = psi_half * (g * Vec2(u_d_v, u_q_v) + h);
  const Vec2 x0(x.i_dt_a, x.i_qt_a);
  const Vec2 xm = a_half * x0 + b_half;
  const Vec2 x1 = a_half * xm + b_half;

  const PmsmState sm{xm(0), xm(1)};
  PmsmStepResult res;
  res.end = PmsmState{x1(0), x1(1)};
  const PmsmOperatingPoint p0 = evaluate(x, u_d_v, u_q_v, omega_m_rad_s);
  const PmsmOperatingPoint pm = evaluate(sm, u_d_v, u_q_v, omega_m_rad_s);
  res.at_end = evaluate(res.end, u_d_v, u_q_v, omega_m_rad_s);
  const PmsmOperatingPoint& p1 = res.at_end;
  // Simpson's rule over the exact trajectory.
  const auto simpson = [ts_s](double a, double m, double b) { return ts_s * (a + 4.0 * m + b) / 6.0; };
  res.torque_mean_nm = simpson(p0.torque_nm, pm.torque_nm, p1.torque_nm) / ts_s;
  res.e_in_j = simpson(p0.p_in_w, pm.p_in_w, p1.p_in_w);
  res.e_inverter_j = simpson(p0.p_inverter_w, pm.p_inverter_w, p1.p_inverter_w);
  res.inverter_refused = int{p0.inverter_refused} + int{pm.inverter_refused} + int{p1.inverter_refused};
  res.e_copper_j = simpson(p0.p_copper_w, pm.p_copper_w, p1.p_copper_w);
  res.e_series_j = simpson(p0.p_series_w, pm.p_series_w, p1.p_series_w);
  res.e_iron_j = simpson(p0.p_iron_w, pm.p_iron_w, p1.p_iron_w);
  res.e_mech_j = simpson(p0.p_mech_w, pm.p_mech_w, p1.p_mech_w);
  res.e_magnetic_change_j = magnetic_energy_j(res.end) - magnetic_energy_j(x);
  return res;
}

PmsmOperatingPoint PmsmCircuit::steady_state(double i_dt_a, double i_qt_a, double omega_m_rad_s) const {
  const double w = motor_.pole_pairs * omega_m_rad_s;
  const double rf = iron_resistance_ohm(w);
  const double r = circuit_resistance_ohm();
  const double v_dm = -w * motor_.lq_h * i_qt_a;
  const double v_qm = w * (motor_.ld_h * i_dt_a + motor_.psi_f_wb);
  const double i_d = i_dt_a + v_dm / rf;
  const double i_q = i_qt_a + v_qm / rf;
  return evaluate(PmsmState{i_dt_a, i_qt_a}, r * i_d + v_dm, r * i_q + v_qm, omega_m_rad_s);
}

namespace {

/// Interval of s for which |a + b s| <= radius (2-vectors). Returns false if empty.
bool circle_interval(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius, double& lo, double& hi) {
  const double qa = b.squaredNorm();
  const double qb = 2.0 * a.dot(b);
  const double qc = a.squaredNorm() - radius * radius;
  if (qa <= 0.0) {
    lo = -1e300;
    hi = 1e300;
    return qc <= 0.0;
  }
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) {
    return false;
  }
  const double sq = std::sqrt(disc);
  lo = (-qb - sq) / (2.0 * qa);
  hi = (-qb + sq) / (2.0 * qa);
  return true;
}

}  // namespace

TorqueLimits PmsmCircuit::torque_limits(double omega_m_rad_s) const {
  // Steady state with i_dt = 0 is affine in s = i_qt: current i = a_i + b_i s, voltage u = a_u + b_u s.
  const PmsmOperatingPoint p0 = steady_state(0.0, 0.0, omega_m_rad_s);
  const PmsmOperatingPoint p1 = steady_state(0.0, 1.0, omega_m_rad_s);
  const Eigen::Vector2d ai(p0.i_d_a, p0.i_q_a);
  const Eigen::Vector2d bi = Eigen::Vector2d(p1.i_d_a, p1.i_q_a) - ai;
  const Eigen::Vector2d au(p0.u_d_v, p0.u_q_v);
  const Eigen::Vector2d bu = Eigen::Vector2d(p1.u_d_v, p1.u_q_v) - au;
  double ilo = 0.0;
  double ihi = 0.0;
  double ulo = 0.0;
  double uhi = 0.0;
  if (!circle_interval(ai, bi, motor_.i_max_a, ilo, ihi) || !circle_interval(au, bu, inverter_.u_max_v(), ulo, uhi)) {
    return {};
  }
  const double lo = std::max(ilo, ulo);
  const double hi = std::min(ihi, uhi);
  if (lo > hi) {
    return {};
  }
  const double kt = 1.5 * motor_.pole_pairs * motor_.psi_f_wb;
  TorqueLimits lim{std::max(0.0, hi * kt), std::min(0.0, lo * kt)};
  if (motor_.power_max_w > 0.0 && std::abs(omega_m_rad_s) > 1e-9) {
    const double t_pow = motor_.power_max_w / std::abs(omega_m_rad_s);
    lim.max_nm = std::min(lim.max_nm, t_pow);
    lim.min_nm = std::max(lim.min_nm, -t_pow);
  }
  return lim;
}

}  // namespace ev4wd

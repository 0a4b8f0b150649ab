#include "model/pmsm_control_model.hpp"

#include "model/expm.hpp"

namespace ev4wd {

PmsmControlModel::PmsmControlModel(const MotorParams& motor, const InverterParams& inverter)
    : circuit_(motor, inverter),
      ls_h_(0.5 * (motor.ld_h + motor.lq_h)),
      rs_ohm_(motor.rs_ohm + inverter.series_r_ohm) {}

void PmsmControlModel::continuous(double omega_e_rad_s, Eigen::Matrix2d& f, Eigen::Matrix2d& g,
                                  Eigen::Vector2d& h) const {
  const double w = omega_e_rad_s;
  const double rf = circuit_.iron_resistance_ohm(w);
  f << -rs_ohm_ / ls_h_, w, -w, -rs_ohm_ / ls_h_;
  g << 1.0 / ls_h_, -w / rf, w / rf, 1.0 / ls_h_;
  h << 0.0, -w * motor().psi_f_wb / ls_h_;
}

PmsmDiscreteModel PmsmControlModel::discretise(double omega_e_rad_s, double ts_s) const {
  Eigen::Matrix2d f;
  Eigen::Matrix2d g;
  Eigen::Vector2d h;
  continuous(omega_e_rad_s, f, g, h);
  // A = exp(F Ts), B = Psi G, c = Psi h with Psi = int_0^Ts exp(F s) ds (equal to F^-1 (A - I) of eq. 13).
  Eigen::Matrix2d integral;
  PmsmDiscreteModel m;
  zoh_2x2(f, ts_s, m.a, integral);
  m.b = integral * g;
  m.c = integral * h;
  const double pn = motor().pole_pairs;
  const double psi = motor().psi_f_wb;
  const double rf = circuit_.iron_resistance_ohm(omega_e_rad_s);
  m.torque_row << -1.5 * pn * psi * omega_e_rad_s * ls_h_ / rf, 1.5 * pn * psi;
  m.torque_offset_nm = -1.5 * pn * psi * psi * omega_e_rad_s / rf;
  return m;
}

double PmsmControlModel::torque_nm(double i_d_a, double i_q_a, double omega_e_rad_s) const {
  const double pn = motor().pole_pairs;
  const double psi = motor().psi_f_wb;
  const double rf = circuit_.iron_resistance_ohm(omega_e_rad_s);
  return 1.5 * (pn * psi * i_q_a - pn * psi * omega_e_rad_s * ls_h_ / rf * i_d_a - pn * psi * psi * omega_e_rad_s / rf);
}

}  // namespace ev4wd

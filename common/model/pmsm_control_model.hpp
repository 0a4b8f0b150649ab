// Seed 000's simplified PMSM control model with iron losses (eq. 12) and its discretisation (eq. 13).
// Surface PMSM (Ld = Lq = Ls), w_e^2 Ls^2 / Rf^2 << 1 and Rs / Rf << 1. State: stator currents (i_d, i_q), which
// are what a drive measures. This is what the MPC predicts with; the plant runs the exact circuit (pmsm.hpp).
// Amplitude-invariant convention: torque and power carry 1.5.
#pragma once

#include <Eigen/Core>

#include "model/pmsm.hpp"

namespace ev4wd {

/// x(k+1) = A x(k) + B u(k) + c ;  T(k) = t_i . x(k) + t0  (all for one frozen electrical speed).
struct PmsmDiscreteModel {
  Eigen::Matrix2d a;
  Eigen::Matrix2d b;
  Eigen::Vector2d c;
  Eigen::RowVector2d torque_row;  ///< dT/d(i_d, i_q)
  double torque_offset_nm = 0.0;  ///< the iron-loss drag torque term of eq. 12
};

class PmsmControlModel {
 public:
  PmsmControlModel(const MotorParams& motor, const InverterParams& inverter);

  /// Seed 000 eq. 12 for a frozen w_e: d/dt x = F x + G u + h.
  void continuous(double omega_e_rad_s, Eigen::Matrix2d& f, Eigen::Matrix2d& g, Eigen::Vector2d& h) const;

  /// Seed 000 eq. 13: exact ZOH discretisation over ts (matrix exponential, w_e frozen over the step).
  [[nodiscard]] PmsmDiscreteModel discretise(double omega_e_rad_s, double ts_s) const;

  /// Seed 000 eq. 12 torque: T = 1.5 (pn psi_f i_q - pn psi_f w_e Ls / Rf i_d - pn psi_f^2 w_e / Rf).
  [[nodiscard]] double torque_nm(double i_d_a, double i_q_a, double omega_e_rad_s) const;

  [[nodiscard]] double resistance_ohm() const { return rs_ohm_; }
  [[nodiscard]] double iron_resistance_ohm(double omega_e_rad_s) const {
    return circuit_.iron_resistance_ohm(omega_e_rad_s);
  }
  [[nodiscard]] const MotorParams& motor() const { return circuit_.motor(); }

 private:
  PmsmCircuit circuit_;  // for Rf(w_e) only: one definition of eq. 18
  double ls_h_;
  double rs_ohm_;  // stator + series resistance: the model knows about the rear power resistors
};

}  // namespace ev4wd

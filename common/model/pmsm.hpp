// Permanent-magnet synchronous motor with iron losses: the exact d-q equivalent circuit of seed 000 Fig. 2
// (eqs. 8-11, restated in reference models.md). This is the plant-side model; the MPC uses the simplified
// control model in pmsm_control_model.hpp, so the mismatch between the two is real.
//
// Convention: amplitude-invariant d-q transform everywhere in ev4wd, so torque and power carry the factor 1.5
// (seed 000 writes them without it, i.e. power-invariant). State: the magnetising (torque) currents i_dt, i_qt.
#pragma once

#include <Eigen/Core>

#include "model/inverter_loss.hpp"

namespace ev4wd {

struct MotorParams {
  int pole_pairs = 8;
  double psi_f_wb = 0.12;                  ///< permanent-magnet flux linkage
  double rs_ohm = 0.12;                    ///< stator resistance per phase
  double ld_h = 1.0e-3;                    ///< d-axis inductance
  double lq_h = 1.0e-3;                    ///< q-axis inductance
  double ke_s = 0.008;                     ///< eddy-current term of 1/Rf (seed 000 eq. 18), siemens
  double kh_s_rad_s = 4.5;                 ///< hysteresis term of 1/Rf = Ke + Kh / w_e, siemens * electrical rad/s
  double iron_omega_e_floor_rad_s = 50.0;  ///< below this |w_e|, Rf is held at its value here (safe at standstill)
  double i_max_a = 70.0;                   ///< peak phase-current amplitude (inverter and motor rating)
  double power_max_w = 0.0;                ///< mechanical power limit, 0 = none
};

struct InverterParams {
  double vdc_v = 300.0;         ///< DC bus voltage
  double series_r_ohm = 0.0;    ///< power resistor in series with each phase (seed 000's low-efficiency rear pair)
  InverterLossParams losses{};  ///< power-stage conduction and switching losses (inverter_loss.hpp); zero: lossless
  /// Linear-modulation limit: the voltage circle radius Vdc / sqrt(3) (models.md, inverter).
  [[nodiscard]] double u_max_v() const;
};

/// One wheel's electric drive: motor plus the inverter that feeds it.
struct DriveParams {
  MotorParams motor;
  InverterParams inverter;
};

struct PmsmState {
  double i_dt_a = 0.0;
  double i_qt_a = 0.0;
};

/// Everything the circuit says at one instant for given terminal voltages and speed.
struct PmsmOperatingPoint {
  double i_d_a = 0.0;  ///< stator current = magnetising + iron-loss current
  double i_q_a = 0.0;
  double v_dm_v = 0.0;  ///< magnetising-branch voltages
  double v_qm_v = 0.0;
  double u_d_v = 0.0;  ///< terminal voltages at the inverter output
  double u_q_v = 0.0;
  double di_dt_dt = 0.0;  ///< d/dt of the state
  double di_qt_dt = 0.0;
  double torque_nm = 0.0;
  double p_in_w = 0.0;        ///< 1.5 (u_d i_d + u_q i_q)
  double p_copper_w = 0.0;    ///< 1.5 Rs |i|^2
  double p_series_w = 0.0;    ///< 1.5 R_series |i|^2
  double p_iron_w = 0.0;      ///< 1.5 |v_m|^2 / Rf
  double p_mech_w = 0.0;      ///< T w_m
  double p_magnetic_w = 0.0;  ///< d/dt 0.75 (Ld i_dt^2 + Lq i_qt^2)
  /// Power-stage loss (inverter_loss.hpp) at these currents and voltages: the drive draws p_in_w + p_inverter_w
  /// from the DC bus.
  double p_inverter_w = 0.0;
  bool inverter_refused = false;  ///< the loss model refused its input (modulation beyond 2 / sqrt 3): at the limit
};

/// Result of one zero-order-hold step: end state plus energies integrated over the step (Simpson's rule on the
/// exact trajectory at 0, Ts/2, Ts).
struct PmsmStepResult {
  PmsmState end;
  PmsmOperatingPoint at_end;  ///< with the step's voltages; currents are those at the end of the step
  double torque_mean_nm = 0.0;
  double e_in_j = 0.0;  ///< at the motor terminals (the DC bus gives e_in_j + e_inverter_j)
  double e_inverter_j = 0.0;
  int inverter_refused = 0;  ///< of the step's three loss evaluations, those the model refused (inverter_loss.hpp)
  double e_copper_j = 0.0;
  double e_series_j = 0.0;
  double e_iron_j = 0.0;
  double e_mech_j = 0.0;  ///< torque times the (frozen) speed of the step
  double e_magnetic_change_j = 0.0;
};

struct TorqueLimits {
  double max_nm = 0.0;
  double min_nm = 0.0;
};

class PmsmCircuit {
 public:
  using Mat2 = Eigen::Matrix2d;
  using Vec2 = Eigen::Vector2d;

  PmsmCircuit(const MotorParams& motor, const InverterParams& inverter);

  [[nodiscard]] const MotorParams& motor() const { return motor_; }
  [[nodiscard]] const InverterParams& inverter() const { return inverter_; }
  /// Stator plus series resistance: what the terminal voltage drives the current through.
  [[nodiscard]] double circuit_resistance_ohm() const { return motor_.rs_ohm + inverter_.series_r_ohm; }

  /// Iron-loss resistance, seed 000 eq. 18: Rf = 1 / (Ke + Kh / |w_e|), |w_e| floored so standstill is finite.
  [[nodiscard]] double iron_resistance_ohm(double omega_e_rad_s) const;

  /// Linear model for a frozen electrical speed: d/dt x = F x + G u + h, x = (i_dt, i_qt), u = (u_d, u_q).
  void linear_model(double omega_e_rad_s, Mat2& f, Mat2& g, Vec2& h) const;

  /// Torque, seed 000 eq. 11 (amplitude-invariant): T = 1.5 pn (psi_f i_qt + (Ld - Lq) i_dt i_qt).
  [[nodiscard]] double torque_nm(const PmsmState& x) const;

  /// The circuit at one instant.
  [[nodiscard]] PmsmOperatingPoint evaluate(const PmsmState& x, double u_d_v, double u_q_v, double omega_m_rad_s) const;

  /// Exact ZOH step over ts with constant voltages and speed (models.md: linear for fixed w_e).
  [[nodiscard]] PmsmStepResult step(const PmsmState& x, double u_d_v, double u_q_v, double omega_m_rad_s,
                                    double ts_s) const;

  /// Steady state (d/dt = 0) with given magnetising currents: the terminal voltages and all powers.
  [[nodiscard]] PmsmOperatingPoint steady_state(double i_dt_a, double i_qt_a, double omega_m_rad_s) const;

  /// Torque range reachable in steady state at this speed with i_dt = 0, within the current limit (stator current
  /// amplitude), the voltage circle and the power limit. Empty range (both 0) when back-EMF exceeds the bus.
  [[nodiscard]] TorqueLimits torque_limits(double omega_m_rad_s) const;

  /// Magnetic energy 0.75 (Ld i_dt^2 + Lq i_qt^2).
  [[nodiscard]] double magnetic_energy_j(const PmsmState& x) const;

 private:
  MotorParams motor_;
  InverterParams inverter_;
};

}  // namespace ev4wd

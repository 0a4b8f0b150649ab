// Field-oriented current control of one wheel's PMSM: torque reference -> current references -> d-q voltages.
// The benchmarks' per-wheel torque control (seed 000 Sec. IV-A: "each torque realised by closed-loop FOC").
// A model-based (deadbeat-type predictive) current controller in the rotor frame: the magnetising currents are
// reconstructed from the measured stator currents and the voltage applied over the last period, and the voltage
// is chosen through the drive's exact ZOH model so that the currents cover a fixed fraction of the remaining
// error per period. At in-wheel speeds w_e Ts reaches 0.7 rad, where a PI with steady-state decoupling rings and
// overshoots the current limit by 10 %; the discrete model decouples the axes exactly. An integrator inside a
// small-error band removes model mismatch; the voltage vector is cut at the inverter's circle (anti-windup).
#pragma once

#include "model/pmsm.hpp"

namespace ev4wd {

enum class DAxisPolicy {
  kZero,            ///< i_dt = 0 (maximum torque per ampere for a surface PMSM)
  kLossMinimising,  ///< i_dt minimising copper + iron loss at the requested torque (closed form, below)
};

struct FocParams {
  double ts_s = 1e-3;
  double approach_fraction = 0.5;         ///< share of the current error removed per period (closed-loop pole 1 - it)
  double ki_fraction = 0.05;              ///< integrator: this share of the error accumulated per period (in the band)
  double integrate_band_fraction = 0.03;  ///< integrate only while |error| < fraction * i_max
  DAxisPolicy d_axis = DAxisPolicy::kZero;
};

struct FocState {
  double integral_d_a = 0.0;  ///< integral correction of the current target
  double integral_q_a = 0.0;
  double u_d_prev_v = 0.0;  ///< voltage applied over the last period (for the current reconstruction)
  double u_q_prev_v = 0.0;
};

/// Current references for a torque, with the steady-state voltages that hold them.
struct CurrentReference {
  double torque_nm = 0.0;  ///< after clamping to the drive's limits at this speed
  double i_dt_a = 0.0;
  double i_qt_a = 0.0;
  double i_d_a = 0.0;  ///< stator current references
  double i_q_a = 0.0;
  double u_d_ff_v = 0.0;
  double u_q_ff_v = 0.0;
};

struct VoltageCommand {
  double u_d_v = 0.0;
  double u_q_v = 0.0;
  bool voltage_limited = false;
};

class FocController {
 public:
  FocController(const DriveParams& drive, const FocParams& params);

  [[nodiscard]] CurrentReference reference(double torque_nm, double omega_m_rad_s) const;

  /// One control period: measured stator currents in, voltages out (already inside the voltage circle).
  VoltageCommand step(FocState& state, double torque_nm, double i_d_meas_a, double i_q_meas_a,
                      double omega_m_rad_s) const;

  /// Loss-minimising magnetising d current for a given i_qt at this speed: the stationary point of the
  /// steady-state copper + iron loss, which is quadratic in i_dt (derivation in docs/physics.md).
  [[nodiscard]] double loss_minimising_i_dt(double i_qt_a, double omega_m_rad_s) const;

  [[nodiscard]] const PmsmCircuit& circuit() const { return circuit_; }

 private:
  PmsmCircuit circuit_;
  FocParams params_;
};

/// Scale (u_d, u_q) into the circle of radius u_max. Returns true if it had to.
bool clamp_to_circle(double& u_d, double& u_q, double u_max);

}  // namespace ev4wd

#include "control/wheel_unit.hpp"

#include <algorithm>
#include <cmath>

#include "control/drive_limits.hpp"
#include "core/types.hpp"

namespace ev4wd {

WheelUnit::WheelUnit(const DriveParams& drive, const WheelUnitParams& params)
    : foc_(drive, params.foc), params_(params) {}

WheelStepOutput WheelUnit::step(WheelUnitState& state, const WheelCommandIn& cmd, double omega_m_rad_s,
                                double ts_s) const {
  WheelStepOutput out;
  out.limits = circuit().torque_limits(omega_m_rad_s);
  WheelCommandIn c = cmd;
  const bool finite = all_finite(c.torque_nm, c.u_d_v, c.u_q_v);
  const bool known_mode = c.mode == WheelMode::kTorque || c.mode == WheelMode::kVoltage || c.mode == WheelMode::kSafe;
  if (!finite || !known_mode || !std::isfinite(omega_m_rad_s)) {
    ++state.rejected_commands;
    out.health |= wheel_health::kCommandRejected;
    c = WheelCommandIn{};  // safe state
  }
  if (c.mode != WheelMode::kSafe) {
    // The ramp starts from wherever the wheel is, with a slope that ends it within safe_ramp_time_s.
    state.safe_torque_nm = state.torque_mean_nm;
    state.safe_slope_nm_s = params_.safe_ramp_rate_nm_s;
    if (params_.safe_ramp_time_s > 0.0 && std::isfinite(state.torque_mean_nm)) {
      state.safe_slope_nm_s =
          std::max(state.safe_slope_nm_s, std::abs(state.torque_mean_nm) / params_.safe_ramp_time_s);
    }
  }
  double torque_ref = c.torque_nm;
  if (c.mode == WheelMode::kSafe) {
    out.health |= wheel_health::kSafeState;
    const double dt = std::max(state.safe_slope_nm_s, params_.safe_ramp_rate_nm_s) * ts_s;
    state.safe_torque_nm = std::clamp(0.0, state.safe_torque_nm - dt, state.safe_torque_nm + dt);
    torque_ref = state.safe_torque_nm;
  }
  if (c.mode == WheelMode::kVoltage) {
    // The inverter's protection (drive_limits.hpp): voltage circle, current at the end of the step, torque.
    // It predicts from the magnetising state of the simulated backend (on hardware: the current observer's).
    const LimitedVoltage v =
        limit_voltage_command(circuit(), state.motor, c.u_d_v, c.u_q_v, omega_m_rad_s, out.limits, ts_s);
    out.applied.u_d_v = v.u_d_v;
    out.applied.u_q_v = v.u_q_v;
    out.applied.voltage_limited = (v.violated & drive_limit::kVoltage) != 0;
    if ((v.violated & drive_limit::kCurrent) != 0) {
      out.health |= wheel_health::kCurrentLimited;
    }
    if ((v.violated & drive_limit::kTorque) != 0) {
      out.health |= wheel_health::kTorqueLimited;
    }
    if (v.violated != 0) {
      ++state.limited_commands;
    }
    state.foc = FocState{};  // the current loop is not in use; restart it clean when torque mode resumes
  } else {
    // The FOC clamps its torque reference to the limits at this speed (FocController::reference).
    if (torque_ref > out.limits.max_nm || torque_ref < out.limits.min_nm) {
      out.health |= wheel_health::kTorqueLimited;
      if (c.mode == WheelMode::kTorque) {
        ++state.limited_commands;
      }
    }
    out.applied = foc_.step(state.foc, torque_ref, state.i_d_meas_a, state.i_q_meas_a, omega_m_rad_s);
  }
  if (out.applied.voltage_limited) {
    out.health |= wheel_health::kVoltageLimited;
  }
  out.motor = circuit().step(state.motor, out.applied.u_d_v, out.applied.u_q_v, omega_m_rad_s, ts_s);
  state.inverter_loss_refused += out.motor.inverter_refused > 0 ? 1U : 0U;
  state.motor = out.motor.end;
  state.i_d_meas_a = out.motor.at_end.i_d_a;
  state.i_q_meas_a = out.motor.at_end.i_q_a;
  state.torque_mean_nm = out.motor.torque_mean_nm;
  if (std::hypot(state.i_d_meas_a, state.i_q_meas_a) > 1.02 * circuit().motor().i_max_a) {
    out.health |= wheel_health::kOverCurrent;
  }
  return out;
}

}  // namespace ev4wd

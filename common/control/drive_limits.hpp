// The drive's hardware limits as its own protection enforces them, whatever it is told: the inverter's voltage
// circle, the rated peak stator current and the torque range at the present speed. Two users:
//  - the wheel unit (inverter proxy) limits a d-q voltage command through the exact one-step (ZOH) prediction of
//    its own circuit (models.md, "linear for fixed w_e"), so that the stator current at the end of the step and
//    the torque (mean over the step and at its end) stay within the limits;
//  - the plant checks the torque a wheel reports against the same drive model before applying it.
// Pure functions over the circuit; no allocation, never throw, never return a non-finite number.
#pragma once

#include <cstdint>

#include "model/pmsm.hpp"

namespace ev4wd {

/// Which limits a voltage command would have broken (bits, combined with |).
namespace drive_limit {
inline constexpr std::uint32_t kVoltage = 1U << 0;  ///< outside the voltage circle
inline constexpr std::uint32_t kCurrent = 1U << 1;  ///< stator current at the end of the step above i_max
inline constexpr std::uint32_t kTorque = 1U << 2;   ///< torque (mean or end of step) outside the torque limits
}  // namespace drive_limit

struct LimitedVoltage {
  double u_d_v = 0.0;
  double u_q_v = 0.0;
  std::uint32_t violated = 0;  ///< drive_limit bits the command broke; 0: applied unchanged
  bool fallback = false;       ///< no admissible voltage was found: the least-violating safe candidate is applied
};

/// Limit a d-q voltage command for one ZOH step of `circuit` from magnetising state `x` at a frozen speed.
/// An admissible command is returned bit for bit unchanged. Otherwise it is first cut at the voltage circle
/// (radially), then moved along the segment towards a safe voltage u_s until it meets the first limit:
/// u = u_s + t* (u_cmd - u_s), t* the largest t in [0, 1] with every constraint met on [0, t] (each constraint is
/// a quadratic in t because the prediction is affine in u). u_s is the first admissible of: the deadbeat
/// voltages that take x half-way, then all the way, to the state holding the present torque clamped into the
/// limits (i_dt = 0), the one giving that state's steady stator current, then those towards zero current.
[[nodiscard]] LimitedVoltage limit_voltage_command(const PmsmCircuit& circuit, const PmsmState& x, double u_d_v,
                                                   double u_q_v, double omega_m_rad_s, const TorqueLimits& torque,
                                                   double ts_s);

/// Tolerance of the plant's check: the wheel unit holds the mean torque within the limits at the speed of the
/// step, the FOC overshoots by < 2 % in a transient, and the limits move a little with the speed between steps.
struct TorqueCheckTolerance {
  double relative = 0.03;  ///< of the limit's magnitude
  double absolute_nm = 0.5;
};

struct TorqueCheck {
  double torque_nm = 0.0;  ///< the torque to apply: as received, or clamped to the limit
  bool clamped = false;    ///< received torque was beyond limit + tolerance (or not finite: then 0)
};

/// The plant's check of a received wheel torque against the drive's limits at the wheel's speed.
[[nodiscard]] TorqueCheck check_wheel_torque(const TorqueLimits& limits, double torque_nm,
                                             const TorqueCheckTolerance& tol = {});

}  // namespace ev4wd

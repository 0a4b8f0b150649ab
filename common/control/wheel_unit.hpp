// One wheel's drive as the wheel service sees it: the inverter proxy with its simulated backend (the iron-loss
// PMSM circuit), the inverter's voltage circle, the FOC for torque commands and the safe-state ramp.
// On a vehicle the same interface would front the real inverter. Never throws; a non-finite command is rejected
// (counted, flagged) and the wheel ramps to zero torque instead. Like a real inverter's protection it enforces its
// own limits whatever it is told (drive_limits.hpp): a torque command is clamped to the torque limits at the
// present speed; a voltage command is cut so that the voltage stays in the circle, the stator current at the end
// of the step within i_max and the torque within the torque limits. A command that had to be limited is flagged
// and counted.
#pragma once

#include <cstdint>

#include "control/foc.hpp"
#include "model/pmsm.hpp"

namespace ev4wd {

enum class WheelMode : std::uint8_t { kTorque = 0, kVoltage = 1, kSafe = 2 };

struct WheelCommandIn {
  WheelMode mode = WheelMode::kSafe;
  double torque_nm = 0.0;  ///< kTorque
  double u_d_v = 0.0;      ///< kVoltage
  double u_q_v = 0.0;
};

/// Health bits published in WheelState.health.
namespace wheel_health {
inline constexpr std::uint32_t kVoltageLimited = 1U << 0;   ///< the command was cut at the voltage circle
inline constexpr std::uint32_t kOverCurrent = 1U << 1;      ///< stator current above the rated peak
inline constexpr std::uint32_t kSafeState = 1U << 2;        ///< ramping to / holding zero torque
inline constexpr std::uint32_t kCommandRejected = 1U << 3;  ///< last command was non-finite or malformed
inline constexpr std::uint32_t kTorqueLimited = 1U << 4;    ///< torque (command, or voltage command's) held in limits
inline constexpr std::uint32_t kCommandStale = 1U << 5;     ///< no fresh command within the timeout (service)
inline constexpr std::uint32_t kCurrentLimited = 1U << 6;   ///< voltage command cut to keep the current within i_max
// Self-reported drive faults (control/wheel_fault.hpp; docs/faults.md): the inverter says what it can still do.
inline constexpr std::uint32_t kTorqueLost = 1U << 7;   ///< no torque at all: the bridge is off, the wheel rolls free
inline constexpr std::uint32_t kTorqueStuck = 1U << 8;  ///< torque held at its value at the fault, whatever is asked
inline constexpr std::uint32_t kDerated = 1U << 9;      ///< over-temperature: limits cut to a fraction (bits 16..23)
/// With kDerated: the fraction of the torque limits still available, in percent (0..100), in bits 16..23.
inline constexpr unsigned kDeratePercentShift = 16;
inline constexpr std::uint32_t kDeratePercentMask = 0xFFU << kDeratePercentShift;
}  // namespace wheel_health

/// The safe-state ramp brings the torque reference to zero within `safe_ramp_time_s` from any torque (the torque
/// follows through the current loop, FocParams::approach_fraction a period): its slope is the larger of
/// `safe_ramp_rate_nm_s` and |torque at its start| / `safe_ramp_time_s` (why these values: docs/faults.md, "The
/// safe-state ramp"). A non-positive time leaves the fixed slope alone.
struct WheelUnitParams {
  FocParams foc;
  double safe_ramp_rate_nm_s = 2000.0;  ///< least torque slope of the safe-state ramp
  double safe_ramp_time_s = 0.003;      ///< the ramp's longest duration, from any torque
};

struct WheelUnitState {
  PmsmState motor;
  FocState foc;
  double i_d_meas_a = 0.0;  ///< stator currents sampled at the start of the step
  double i_q_meas_a = 0.0;
  double torque_mean_nm = 0.0;   ///< mean torque of the last step
  double safe_torque_nm = 0.0;   ///< present value of the safe-state ramp
  double safe_slope_nm_s = 0.0;  ///< its slope, fixed when it starts (WheelUnitParams)
  std::uint64_t rejected_commands = 0;
  std::uint64_t limited_commands = 0;       ///< commands that had to be limited (torque, voltage or current)
  std::uint64_t inverter_loss_refused = 0;  ///< steps whose inverter loss was evaluated at the SVPWM limit instead
};

struct WheelStepOutput {
  PmsmStepResult motor;
  VoltageCommand applied;
  TorqueLimits limits;  ///< at the speed of this step
  std::uint32_t health = 0;
};

class WheelUnit {
 public:
  WheelUnit(const DriveParams& drive, const WheelUnitParams& params);

  /// Apply one command for one step at the given (frozen) rotor speed.
  WheelStepOutput step(WheelUnitState& state, const WheelCommandIn& cmd, double omega_m_rad_s, double ts_s) const;

  [[nodiscard]] const PmsmCircuit& circuit() const { return foc_.circuit(); }
  [[nodiscard]] const FocController& foc() const { return foc_; }

 private:
  FocController foc_;
  WheelUnitParams params_;
};

}  // namespace ev4wd

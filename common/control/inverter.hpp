// The wheel service's inverter proxy as a hardware interface (ros2_control's style): a backend takes one command
// per step, steps, and reports the drive's state and health. SimulatedInverter is the simulated backend (the
// iron-loss PMSM circuit with FOC and the safe-state ramp: WheelUnit); a real inverter's driver would be another.
// FaultInjector is a decorator over any backend that makes it behave as a drive with a self-reported fault
// (control/wheel_fault.hpp: torque lost, torque stuck, derated to a fraction) and says so in its health bits;
// without a fault it passes everything through unchanged. Memory at construction only; step() never allocates and
// never throws. Not thread-safe.
#pragma once

#include <memory>

#include "control/wheel_fault.hpp"
#include "control/wheel_unit.hpp"

namespace ev4wd {

class InverterBackend {
 public:
  InverterBackend() = default;
  virtual ~InverterBackend() = default;
  InverterBackend(const InverterBackend&) = delete;
  InverterBackend& operator=(const InverterBackend&) = delete;
  InverterBackend(InverterBackend&&) = delete;
  InverterBackend& operator=(InverterBackend&&) = delete;

  /// Apply `cmd` for one step of `ts_s` at the (frozen) rotor speed `omega_m_rad_s`: what the step did, with the
  /// drive's health bits (wheel_health).
  virtual WheelStepOutput step(const WheelCommandIn& cmd, double omega_m_rad_s, double ts_s) = 0;
  /// The state at the start of the next step: measured currents, the mean torque of the last step.
  [[nodiscard]] virtual const WheelUnitState& state() const = 0;
  /// The drive's torque limits at a speed (what it can do when healthy).
  [[nodiscard]] virtual TorqueLimits torque_limits(double omega_m_rad_s) const = 0;
  /// Start over from `state` (a just-started inverter: bridge off, zero currents, is WheelUnitState{}).
  virtual void reset(const WheelUnitState& state) = 0;
};

/// The simulated drive: WheelUnit (control/wheel_unit.hpp) and its state.
class SimulatedInverter final : public InverterBackend {
 public:
  SimulatedInverter(const DriveParams& drive, const WheelUnitParams& params, const WheelUnitState& initial = {})
      : unit_(drive, params), state_(initial) {}

  WheelStepOutput step(const WheelCommandIn& cmd, double omega_m_rad_s, double ts_s) override {
    return unit_.step(state_, cmd, omega_m_rad_s, ts_s);
  }
  [[nodiscard]] const WheelUnitState& state() const override { return state_; }
  [[nodiscard]] TorqueLimits torque_limits(double omega_m_rad_s) const override {
    return unit_.circuit().torque_limits(omega_m_rad_s);
  }
  void reset(const WheelUnitState& state) override { state_ = state; }
  [[nodiscard]] const WheelUnit& unit() const { return unit_; }

 private:
  WheelUnit unit_;
  WheelUnitState state_;
};

/// A backend with a self-reported fault injected: a test double's or the fault signal's (services/wheel).
class FaultInjector final : public InverterBackend {
 public:
  explicit FaultInjector(std::unique_ptr<InverterBackend> inner) : inner_(std::move(inner)) {}

  /// The fault in force from the next step on (kind kNone: none). Returns true if it differs from the one in
  /// force; then a kTorqueStuck fault holds the mean torque of the last step (stuck_torque_nm).
  bool inject(const WheelFault& f);
  [[nodiscard]] const WheelFault& fault() const { return fault_; }
  [[nodiscard]] double stuck_torque_nm() const { return stuck_torque_nm_; }

  /// The inner backend's step with the command the faulty drive obeys (apply_wheel_fault), and the fault's health
  /// bits (wheel_fault_health) added to the ones it reports.
  WheelStepOutput step(const WheelCommandIn& cmd, double omega_m_rad_s, double ts_s) override;
  [[nodiscard]] const WheelUnitState& state() const override { return inner_->state(); }
  [[nodiscard]] TorqueLimits torque_limits(double omega_m_rad_s) const override {
    return inner_->torque_limits(omega_m_rad_s);
  }
  void reset(const WheelUnitState& state) override { inner_->reset(state); }
  [[nodiscard]] InverterBackend& inner() { return *inner_; }

 private:
  std::unique_ptr<InverterBackend> inner_;
  WheelFault fault_{};
  double stuck_torque_nm_ = 0.0;
};

}  // namespace ev4wd

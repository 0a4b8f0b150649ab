// Real time: which of the usable wheels (alive and fresh) the allocation may use, and the share of a wheel that was
// taken back. A wheel that dropped out is taken back only after kRejoinStates consecutive, distinct states without
// an unhealthy bit (a restarted wheel process starts in safe state, with the run's step: services/wheel), and then
// with its torque limits ramped from 0 to full over kRejoinRampTicks, so that its share grows smoothly. A live wheel
// that was only late for a few ticks (stale states on a loaded machine) is taken back at once: the rejoin rule
// applies to a wheel whose liveliness was lost or that reported a drive fault (its process died, hung or was
// restarted: a new process needs far longer than the 50 ms lease to start and be discovered). Fixed size, no
// allocation, never throws. Not thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>

#include "control/wheel_unit.hpp"
#include "core/types.hpp"

namespace ev4wd {

class WheelAdmission {
 public:
  static constexpr int kRejoinStates = 20;
  static constexpr std::uint64_t kRejoinRampTicks = 100;
  /// A state with any of these bits resets the count of healthy states of a rejoining wheel.
  static constexpr std::uint32_t kUnhealthy = wheel_health::kCommandStale | wheel_health::kCommandRejected |
                                              wheel_health::kOverCurrent | wheel_health::kTorqueLost |
                                              wheel_health::kTorqueStuck;

  /// Tick k: `usable`, the wheels alive and fresh and without a drive fault; `live`, those whose liveliness holds;
  /// `faulted`, those reporting a drive fault (torque lost or stuck); per wheel the step and health bits of its
  /// latest WheelState (a tick without a new state neither counts nor resets). Returns the wheels the allocation
  /// may use (bit w: wheel w).
  std::uint32_t admit(std::uint64_t k, std::uint32_t usable, std::uint32_t live, std::uint32_t faulted,
                      const PerWheel<std::uint64_t>& state_step, const PerWheel<std::uint32_t>& state_health);

  /// The wheels taken back at the last admit() (after the rejoin rule: their ramp starts).
  [[nodiscard]] std::uint32_t readmitted() const { return readmitted_; }
  /// The factor on each wheel's torque limits: 1, except while a rejoined wheel's share ramps up.
  [[nodiscard]] const PerWheel<double>& ramp() const { return ramp_; }
  /// Wheels that must pass the rejoin rule before they are used again.
  [[nodiscard]] std::uint32_t rejoining() const { return rejoining_; }

 private:
  std::uint32_t admitted_ = 0xFU;  ///< wheels the allocation may use (every wheel at the start barrier)
  std::uint32_t rejoining_ = 0;
  std::uint32_t readmitted_ = 0;
  PerWheel<int> good_states_{};
  PerWheel<std::uint64_t> counted_step_{};
  PerWheel<std::uint64_t> ramp_start_{};
  PerWheel<bool> ramping_{};
  PerWheel<double> ramp_{1.0, 1.0, 1.0, 1.0};
};

}  // namespace ev4wd

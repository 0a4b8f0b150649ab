// Self-reported faults as set from outside: the queued signal wheel_fault_signal() (SIGRTMIN + 3; ev4wd-chaos sends
// it) carries encode_wheel_fault's value for the wheels it names; value 0 clears every wheel (control/wheel_fault.hpp,
// docs/faults.md). The handler stores the value per wheel in a lock-free atomic; the loop reads it every step.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "control/wheel_fault.hpp"

namespace ev4wd {

/// Per wheel, the fault value last set (0: none).
class WheelFaultSignal {
 public:
  static_assert(std::atomic<int>::is_always_lock_free, "set from a signal handler");

  /// What the signal with value `v` does: sets it for the wheels it names, or clears every wheel (v == 0, or a
  /// value of kind kNone for the wheels it names). Async-signal-safe.
  void receive(int v) noexcept;
  /// The fault in force for wheel w.
  [[nodiscard]] WheelFault fault(std::size_t w) const noexcept {
    return decode_wheel_fault(value_[w].load(std::memory_order_relaxed));
  }

  /// The process's instance, set by the signal once install() was called.
  static WheelFaultSignal& process();
  /// Installs the handler of wheel_fault_signal() that feeds process().
  static void install();

 private:
  std::array<std::atomic<int>, 4> value_{};
};

}  // namespace ev4wd

// The names of the status bits, one table for every place that prints them: the allocator's status
// (AllocatorStatus.status, alloc_status in alloc/strategy.hpp) and the wheels' health (WheelState.health,
// wheel_health in control/wheel_unit.hpp). summary.json counts them under these names (allocator_status_steps,
// wheel_health_wheel_steps), the spy decodes them with them, and docs/status-bits.md lists them; the tests
// (tests/alloc/test_status_bits.cpp) fail when a bit is defined without a row here, or when the doc disagrees.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "alloc/strategy.hpp"
#include "control/wheel_unit.hpp"

namespace ev4wd {

struct StatusBit {
  std::uint32_t bit;      ///< a single bit
  std::string_view name;  ///< the key in summary.json and the spy's name: lower case, words joined by '_'
  std::string_view doc;   ///< one line for docs/status-bits.md
  /// Bits that carry a value of this bit's (not flags of their own) while it is set: not decoded as bits then.
  std::uint32_t field_mask = 0;
};

/// AllocatorStatus.status, in bit order.
inline constexpr std::array kAllocatorStatusBits{
    StatusBit{alloc_status::kInputRejected, "input_rejected", "non-finite input: the last safe command held"},
    StatusBit{alloc_status::kSaturated, "saturated",
              "the demand was beyond what the alive wheels' drive torque limits give, or beyond a stricter limit "
              "the strategy models (tire adhesion, seed 001's eq. 24/27 box)"},
    StatusBit{alloc_status::kFallback, "fallback", "the solver failed: the static split was used"},
    StatusBit{alloc_status::kInaccurate, "inaccurate", "the solver stopped before full accuracy"},
    StatusBit{alloc_status::kNoWheels, "no_wheels", "no wheel alive"},
    StatusBit{alloc_status::kReinitialised, "reinitialised", "warm start discarded (strategy-specific)"},
    StatusBit{alloc_status::kLowSpeedFallback, "low_speed_fallback",
              "mpca-slip near standstill (slip ratios ill-defined): the redistributed pseudo-inverse split"},
    StatusBit{alloc_status::kNoInputs, "no_inputs",
              "distributed, real time: no vehicle state / demand yet, 0 N m commanded"},
    StatusBit{alloc_status::kDegraded, "degraded",
              "distributed, real time: allocated over fewer than four wheels, or with a drive that reports a fault "
              "(torque stuck, derated); with saturated, motion governs its speed reference (docs/faults.md)"},
};

/// WheelState.health, in bit order.
inline constexpr std::array kWheelHealthBits{
    StatusBit{wheel_health::kVoltageLimited, "voltage_limited", "the command was cut at the voltage circle"},
    StatusBit{wheel_health::kOverCurrent, "over_current", "stator current above the rated peak"},
    StatusBit{wheel_health::kSafeState, "safe_state", "ramping to / holding zero torque"},
    StatusBit{wheel_health::kCommandRejected, "command_rejected", "the last command was non-finite or malformed"},
    StatusBit{wheel_health::kTorqueLimited, "torque_limited",
              "the torque (of the command, or of a voltage command) held within the limits"},
    StatusBit{wheel_health::kCommandStale, "command_stale", "no fresh command within the timeout (service)"},
    StatusBit{wheel_health::kCurrentLimited, "current_limited",
              "a voltage command cut to keep the current within i_max"},
    StatusBit{wheel_health::kTorqueLost, "torque_lost",
              "self-reported drive fault: no torque at all, the bridge is off, the wheel rolls free"},
    StatusBit{wheel_health::kTorqueStuck, "torque_stuck",
              "self-reported drive fault: torque held at its value at the fault, whatever is asked"},
    StatusBit{wheel_health::kDerated, "derated",
              "self-reported drive fault, over-temperature: the limits cut to a fraction, in percent in bits 16..23",
              wheel_health::kDeratePercentMask},
};

/// The bit's position (0 for bit 1U << 0); 32 if `bit` is not a single bit.
constexpr unsigned bit_index(std::uint32_t bit) {
  if (bit == 0 || (bit & (bit - 1U)) != 0) {
    return 32;
  }
  unsigned i = 0;
  while ((bit >> i) != 1U) {
    ++i;
  }
  return i;
}

/// Every row one bit, in increasing bit order, names unique and non-empty, no field over a named bit.
constexpr bool well_formed(std::span<const StatusBit> table) {
  std::uint32_t fields = 0;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (bit_index(table[i].bit) == 32 || table[i].name.empty() || table[i].doc.empty() ||
        (i > 0 && table[i].bit <= table[i - 1].bit)) {
      return false;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (table[j].name == table[i].name) {
        return false;
      }
    }
    fields |= table[i].field_mask;
  }
  for (const StatusBit& b : table) {
    if ((fields & b.bit) != 0) {
      return false;
    }
  }
  return true;
}
static_assert(well_formed(kAllocatorStatusBits));
static_assert(well_formed(kWheelHealthBits));

/// The names of the bits set in `mask`, in bit order; a bit without a row as "bit N" (N its position). Bits of a
/// set bit's field_mask are its value, not named. Empty: no bit set.
inline std::vector<std::string> status_bit_names(std::uint32_t mask, std::span<const StatusBit> table) {
  for (const StatusBit& b : table) {
    if ((mask & b.bit) != 0) {
      mask &= ~b.field_mask;
    }
  }
  std::vector<std::string> out;
  for (unsigned i = 0; i < 32; ++i) {
    const std::uint32_t bit = 1U << i;
    if ((mask & bit) == 0) {
      continue;
    }
    std::string name = "bit " + std::to_string(i);
    for (const StatusBit& b : table) {
      if (b.bit == bit) {
        name = b.name;
      }
    }
    out.push_back(std::move(name));
  }
  return out;
}

}  // namespace ev4wd

// A hosted wheel's command intake (ev4wd-wheel): every WheelCommand taken from the wheel's reader is checked (from
// the allocator's writer, finite, for this wheel, in a mode this inverter accepts) and kept or dropped, each counted;
// real time keeps the latest and books its arrival in the loop budget and the loop latency (the wheel's state
// published -> the command computed from it back here), lockstep keeps the command of the step in progress. At a
// real-time tick: the command to apply, or the safe state when none is fresh (kCommandStale), and a deadline miss
// when no command computed from the wheel's last state came back within the period. No DDS here (the service takes
// the samples and asks the reader who wrote them); no allocation. Not thread-safe (the service holds its mutex).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dds/topics.hpp"
#include "rt/latency_histogram.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::svc {

/// Real time: the wheel's part of the loop budget its commands make (docs/summary-json.md, realtime.loop_budget),
/// every hosted wheel in one histogram per hop. Stamps: the WheelState's stamp_ns (written), the WheelCommand's
/// stamp_ns (written by the allocator) and state_stamp_ns (the state it was computed from), its arrival here and the
/// tick that applies it; CLOCK_MONOTONIC in every process.
struct CommandBudget {
  rt::LatencyHistogram command_to_wheel;  ///< WheelCommand written -> taken here
  rt::LatencyHistogram command_to_apply;  ///< taken -> applied by a tick
  rt::LatencyHistogram state_to_command;  ///< WheelState written -> the command computed from it taken here
  rt::LatencyHistogram state_to_apply;    ///< WheelState written -> that command applied

  /// Registers every hop with the real-time report under its name (this object must outlive report.write()).
  void add_hops(RealtimeReport& report) const {
    report.add_hop("command_to_wheel", &command_to_wheel);
    report.add_hop("command_to_apply", &command_to_apply);
    report.add_hop("state_to_command", &state_to_command);
    report.add_hop("state_to_apply", &state_to_apply);
  }
};

/// The bit per ev4wd_CommandMode of the modes named "torque", "voltage" or "safe" (--command-modes).
[[nodiscard]] std::uint32_t command_mode_mask(const std::vector<std::string>& names);

struct CommandIntake {
  enum class Verdict { kKept, kForeign, kRefused, kOtherStep };

  /// One command taken for wheel `wheel`, whose next step is `step`, at `now_ns`. `from_allocator`: its writer is the
  /// allocator's (HostedWheel::from_allocator). Every refusal is logged (rate-limited).
  Verdict offer(const ev4wd_WheelCommand& c, bool from_allocator, std::size_t wheel, std::uint64_t step, bool realtime,
                std::int64_t now_ns, CommandBudget& budget, RateLimitedLog& log);

  /// The command a real-time tick applies, and the health bits the tick adds to the wheel's state.
  struct Applied {
    ev4wd_WheelCommand cmd{};
    std::uint32_t extra_health = 0;
  };
  /// Real time, at tick k of a loop that began at k0, at `now_ns`: the latest command if it is at most `timeout_ns`
  /// old, else the safe state (kCommandStale, counted in stale_steps). A command's first tick books its apply hops.
  Applied at_tick(std::uint64_t k, std::uint64_t k0, std::int64_t now_ns, std::int64_t timeout_ns,
                  CommandBudget& budget);

  std::uint32_t accepted_modes = 0x7U;  ///< bit per ev4wd_CommandMode this inverter accepts
  // the command of the step in progress (lockstep) / the latest (real time)
  bool have_cmd = false;
  ev4wd_WheelCommand cmd{};
  std::int64_t cmd_arrival_ns = 0;
  bool cmd_applied = true;               ///< real time: the latest command was used by a tick
  std::int64_t last_state_stamp_ns = 0;  ///< the stamp of the wheel's last WheelState (set when it is written)
  double last_latency_us = 0.0;
  LatencyStats latency;               ///< real time: the loop latency of every command computed from the last state
  std::uint32_t deadline_misses = 0;  ///< real time: ticks without a command computed from the last state
  std::uint32_t rejected = 0;         ///< commands dropped as invalid or not from the allocator
  std::uint64_t stale_steps = 0;      ///< real time: ticks in the safe state (no fresh command)
  std::uint64_t taken = 0;            ///< every command taken from the reader
  std::uint64_t foreign = 0;          ///< of them: not from the allocator (dropped)
  std::uint64_t overwritten = 0;      ///< of them: replaced by a newer one before any tick applied it
};

}  // namespace ev4wd::svc

// Real time: the allocator's part of the loop budget (docs/summary-json.md, realtime.loop_budget), one histogram
// per hop; stamps on CLOCK_MONOTONIC, as the wheels' WheelState.stamp_ns. No allocation.
#pragma once

#include <cstdint>

#include "rt/latency_histogram.hpp"
#include "runtime/realtime.hpp"

namespace ev4wd::svc {

struct AllocatorBudget {
  rt::LatencyHistogram state_to_allocator;  ///< WheelState written (its stamp_ns) -> taken here, every state
  rt::LatencyHistogram allocator_to_solve;  ///< the tick's last WheelState taken -> solve start
  rt::LatencyHistogram solve;               ///< the strategy's allocate()
  rt::LatencyHistogram solve_to_command;    ///< solve end -> WheelCommand stamp_ns (before the first write)
  rt::LatencyHistogram command_write;       ///< the four WheelCommands written and flushed
  rt::LatencyHistogram allocator_wait;      ///< woken -> the tick's inputs complete (or the wait given up)
  rt::LatencyHistogram wake_late;           ///< tick due -> woken
  std::int64_t last_state_taken_ns = 0;
  std::int64_t solve_end_ns = 0;

  /// A WheelState stamped `stamp_ns` (by its wheel) taken here at `taken_ns`.
  void state_taken(std::int64_t stamp_ns, std::int64_t taken_ns) noexcept {
    state_to_allocator.add_interval_ns(stamp_ns, taken_ns);
    last_state_taken_ns = taken_ns;
  }
  /// The strategy ran from `start_ns` to `end_ns`; allocator_to_solve from the last WheelState taken (none before
  /// the first).
  void solved(std::int64_t start_ns, std::int64_t end_ns) noexcept {
    solve_end_ns = end_ns;
    if (last_state_taken_ns != 0) {
      allocator_to_solve.add_ns(start_ns - last_state_taken_ns);
    }
    solve.add_ns(end_ns - start_ns);
  }
  /// The commands stamped `stamp_ns` were written and flushed by `written_ns`; solve_to_command once per solve
  /// (none for the commands of a tick without inputs).
  void commands_written(std::int64_t stamp_ns, std::int64_t written_ns) noexcept {
    if (solve_end_ns != 0) {
      solve_to_command.add_ns(stamp_ns - solve_end_ns);
      solve_end_ns = 0;
    }
    command_write.add_ns(written_ns - stamp_ns);
  }

  /// Registers every hop with the real-time report under its name (this object must outlive report.write()).
  void add_hops(RealtimeReport& report) const {
    report.add_hop("state_to_allocator", &state_to_allocator);
    report.add_hop("allocator_to_solve", &allocator_to_solve);
    report.add_hop("solve", &solve);
    report.add_hop("solve_to_command", &solve_to_command);
    report.add_hop("command_write", &command_write);
    report.add_hop("allocator_wait", &allocator_wait);
    report.add_hop("wake_late", &wake_late);
  }
};

}  // namespace ev4wd::svc

// The loop budget of a distributed real-time run: the services' real-time reports (common/runtime/realtime.hpp,
// RealtimeReport: one JSON per process) merged into summary.json's realtime.scheduling, realtime.resources and
// realtime.loop_budget (docs/summary-json.md). A hop that several processes measure (the four wheels) is one
// histogram of all their samples, not a statistic of statistics.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

namespace ev4wd::rt {

/// The loop's stamps in order, as hops between consecutive stamps, then the end-to-end spans; which service
/// measures each. WheelState written (wheel) -> taken by the allocator -> solve start -> solve end -> WheelCommand
/// written -> taken by the wheel -> applied by the wheel's tick.
struct HopInfo {
  std::string_view name;
  std::string_view measured_by;  ///< "allocator" or "wheels"
  std::string_view from_to;
};
inline constexpr std::array<HopInfo, 9> kLoopHops{{
    {"state_to_allocator", "allocator", "WheelState written -> taken by the allocator"},
    {"allocator_to_solve", "allocator", "the tick's last WheelState taken -> solve start"},
    {"solve", "allocator", "solve start -> solve end"},
    {"solve_to_command", "allocator", "solve end -> WheelCommand written"},
    {"command_to_wheel", "wheels", "WheelCommand written -> taken by the wheel"},
    {"command_to_apply", "wheels", "WheelCommand taken -> applied by the wheel's tick"},
    {"state_to_command", "wheels", "end to end: WheelState written -> the command computed from it taken"},
    {"state_to_apply", "wheels", "end to end: WheelState written -> the command computed from it applied"},
    {"command_write", "allocator", "the four WheelCommands written and flushed (inside command_to_wheel)"},
}};

/// {"scheduling": {service: ...}, "resources": {service: ...}, "own_stalls": {service: ...} (the services that
/// track them), "loop_budget": {"hops": {name: {n, p50, p99, p999,
/// max, mean, measured_by, from_to}}, "order": [names], "allocator_wait": {...}, "wake_late": {service: {...}},
/// "counts": {...}, "services": [...]}} from the reports. A hop no report measured is absent from "hops" (and
/// from "order"). Throws nlohmann::json::exception on a malformed report.
nlohmann::json merge_realtime_reports(const std::vector<nlohmann::json>& reports);

}  // namespace ev4wd::rt

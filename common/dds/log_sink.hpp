// Cyclone DDS's own log (warnings and errors it prints, e.g. a sample its deserialiser refused: an enum value out
// of range) routed into the service's log, rate limited and counted: a flood of bad samples must not flood the log
// or go uncounted.
#pragma once

#include <cstdint>

namespace ev4wd::dds {

/// Installs the sink for this process (idempotent). Lines are passed to spdlog at most once per second, with the
/// number suppressed since the last one.
void route_cyclone_log();

/// Cyclone log messages seen so far, and how many of them were not passed on (rate limit).
struct CycloneLogCounts {
  std::uint64_t messages = 0;
  std::uint64_t suppressed = 0;
};
[[nodiscard]] CycloneLogCounts cyclone_log_counts() noexcept;

}  // namespace ev4wd::dds

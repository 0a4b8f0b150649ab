// ev4wd-chaos's fault log, OUT/faults.jsonl: one JSON object per line, flushed at once (a crash of this tool keeps
// what was logged), each with its clocks (docs/faults.md).
#pragma once

#include <cstdint>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace ev4wd::chaos {

/// CLOCK_REALTIME in ns.
int64_t wall_ns();
/// UTC, ISO 8601 with microseconds: 2026-01-31T12:00:00.000123Z.
std::string iso_time(int64_t wall_ns);

class FaultLog {
 public:
  /// Truncates `path`; throws std::runtime_error if it cannot be written.
  explicit FaultLog(const std::string& path);
  /// Adds the clocks: wall time (UTC), CLOCK_MONOTONIC (the services' stamps), run time and step of the run
  /// (epoch_ns 0: no run yet).
  void write(nlohmann::json e, int64_t mono, int64_t epoch_ns, double dt_s);

 private:
  std::ofstream f_;
  std::uint64_t seq_ = 0;
};

}  // namespace ev4wd::chaos

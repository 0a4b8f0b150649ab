// The allocator's DDS endpoints: VehicleState, MotionDemand and WheelState in (a WheelState counts only from a writer
// in its wheel's partition: `ws_writers`), one WheelCommand writer per wheel, each on that wheel's own topic ("send
// each wheel only its own command", docs/dds.md), and AllocatorStatus out; what discovery has matched (the start
// barrier) and what it still lacks (the start-up log). The service takes from the readers and writes the status.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "control/wheel_unit.hpp"
#include "core/types.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::svc {

struct AllocatorEndpoints {
  explicit AllocatorEndpoints(ServiceShell& shell);

  /// Every expected peer endpoint matched: a reader per wheel's commands, the recorder's status reader (o.recorder),
  /// the plant's and motion's writers and o.wheel_writers WheelState writers. Matched endpoints only: a liveliness
  /// lease that lapses on a loaded machine must not hold the start (it did: 50 ms leases flap there).
  [[nodiscard]] bool matched(const ServiceOptions& o) const;
  /// What is not matched yet, e.g. " VehicleState writer (plant); WheelState writers: 3 of 4;" ("nothing" if all is).
  [[nodiscard]] std::string pending(const ServiceOptions& o) const;

  /// Writes the commands of step k, each stamped `stamp_ns` and with the stamp of the state of its wheel it was
  /// computed from (`states`), and flushes them (one packet per wheel with batched writes); a failed write is logged.
  void write_commands(const PerWheel<WheelCommandIn>& commands, std::uint64_t k, std::int64_t stamp_ns,
                      const PerWheel<ev4wd_WheelState>& states, RateLimitedLog& log);

  /// Writes AllocatorStatus `st` of step k; a failed write is logged. The telemetry (recorder, spy) is flushed every
  /// kTelemetryBatch steps and at the last of `steps`: with batched writes (lockstep) in one packet.
  void write_status(const ev4wd_AllocatorStatus& st, std::uint64_t k, std::uint64_t steps, RateLimitedLog& log);
  static constexpr std::uint64_t kTelemetryBatch = 16;

  dds::Topic<ev4wd_VehicleState> vs_topic;
  dds::Topic<ev4wd_MotionDemand> md_topic;
  dds::Topic<ev4wd_WheelState> ws_topic;
  dds::Topic<ev4wd_AllocatorStatus> as_topic;
  dds::Writer<ev4wd_AllocatorStatus> status_writer;
  dds::Reader<ev4wd_VehicleState> vs_reader;
  dds::Reader<ev4wd_MotionDemand> md_reader;
  dds::Reader<ev4wd_WheelState> ws_reader;
  dds::WheelWriters ws_writers;  ///< a wheel's state counts only from a writer in that wheel's partition
  std::array<dds::Topic<ev4wd_WheelCommand>, kWheels> cmd_topics;
  std::array<dds::Writer<ev4wd_WheelCommand>, kWheels> cmd_writers;
};

}  // namespace ev4wd::svc

// The DDS side of a wheel hosted by a wheel process (services/wheel): its command topic and reader, its state
// writer (its own, or the process's shared one) and its command intake (what it holds, took and counted), next to its
// drive (WheelHost). The wheel service's listener and loop fill it under the service's mutex.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "wheelhost/command_intake.hpp"
#include "wheelhost/wheel_host.hpp"

namespace ev4wd::svc {

/// A hosted wheel's DDS side: its command topic and reader, its state writer, its command intake.
struct HostedWheel {
  HostedDrive& drive;    ///< the wheel's inverter backend and steps (WheelHost)
  std::size_t slot = 0;  ///< its index in the WheelHost
  std::size_t w = 0;
  dds::Topic<ev4wd_WheelCommand> cmd_topic;
  dds::Reader<ev4wd_WheelCommand> cmd_reader;
  dds::Writer<ev4wd_WheelState> own_writer;
  dds::Writer<ev4wd_WheelState>* state_writer = &own_writer;  // own, or the process's shared one
  CommandIntake intake;  ///< the command of the step in progress (lockstep) / the latest (real time), the counts

  HostedWheel(HostedDrive& d, std::size_t i, ServiceShell& shell)
      : drive(d),
        slot(i),
        w(d.wheel),
        cmd_topic(shell.participant(), dds::qos_spec(dds::TopicKind::kWheelCommand, shell.clock()),
                  wheel_command_topic_name(w).c_str()),
        cmd_reader(shell.participant(), cmd_topic, command_reader_spec(shell.clock())) {}

  /// The inverter obeys the allocator only: a command from any other writer (identity in USER_DATA) is dropped
  /// and counted. The identity of a writer is resolved once (allocates; a new writer is rare) and then cached.
  bool from_allocator(dds_instance_handle_t publication);

  /// A bounded queue drained by listener on every arrival (real time: from construction on): a command that
  /// reaches the wheel is taken and then used, overwritten by a newer one before a tick applied it, or dropped,
  /// each counted. KEEP_ALL, not KEEP_LAST: all writers share the wheel's instance, so a KEEP_LAST history lets a
  /// flood push the allocator's commands out uncounted (measured with depth 64: 8 % of a flood and 7 % of the
  /// allocator's commands vanished). The bound keeps memory fixed; a reader at its bound makes Cyclone hold back
  /// delivery (reliable back-pressure on every writer), so it is sized far above what a draining listener holds
  /// (measured with a bound of 64 and no listener yet: a flood before the run kept RUN_START from the wheel).
  /// On shared memory (--transport shm) the reader is KEEP_LAST kShmCommandDepth instead: Cyclone 0.10 carries no
  /// KEEP_ALL reader over shared memory, and iceoryx's queue drops the oldest sample when full without telling the
  /// reader, so there a flood is counted only as far as it reached the reader (a shm system runs without DDS
  /// Security, whose access control is what keeps other writers off the topic: docs/dds.md, "Transport").
  static dds::QosSpec command_reader_spec(dds::Clock clock);
  static constexpr int32_t kCommandQueue = 4096;
  static constexpr int32_t kShmCommandDepth = 16;

  std::array<std::pair<dds_instance_handle_t, bool>, 16> writers{};
  std::size_t n_writers = 0;
};

/// Real time, at the end of the run: per hosted wheel its loop latency, deadline misses (of `steps`) and steps in the
/// safe state, in the log.
void log_wheel_summary(const std::vector<std::unique_ptr<HostedWheel>>& wheels, std::uint64_t steps);

/// Real time: the hosted wheels' latency and deadline statistics, their command counts and what the DDS reader
/// refused or lost, as JSON in `path` (`--stats-file`); `steps`, the run's.
void write_wheel_stats(const std::string& path, const std::vector<std::unique_ptr<HostedWheel>>& wheels,
                       std::uint64_t steps);

}  // namespace ev4wd::svc

#include "allocator/endpoints.hpp"

#include "runtime/intake.hpp"

namespace ev4wd::svc {

AllocatorEndpoints::AllocatorEndpoints(ServiceShell& shell)
    : vs_topic(shell.participant(), shell.clock()),
      md_topic(shell.participant(), shell.clock()),
      ws_topic(shell.participant(), shell.clock()),
      as_topic(shell.participant(), shell.clock()),
      status_writer(shell.participant(), as_topic,
                    recorded_writer_spec(dds::TopicKind::kAllocatorStatus, shell.clock()), "allocator"),
      vs_reader(shell.participant(), vs_topic),
      md_reader(shell.participant(), md_topic),
      ws_reader(shell.participant(), ws_topic),
      ws_writers(ws_reader) {
  for (std::size_t w = 0; w < kWheels; ++w) {
    cmd_topics[w] =
        dds::Topic<ev4wd_WheelCommand>(shell.participant(), dds::qos_spec(dds::TopicKind::kWheelCommand, shell.clock()),
                                       wheel_command_topic_name(w).c_str());
    cmd_writers[w] = dds::Writer<ev4wd_WheelCommand>(shell.participant(), cmd_topics[w], "allocator");
  }
}

bool AllocatorEndpoints::matched(const ServiceOptions& o) const {
  for (const auto& wr : cmd_writers) {
    if (wr.matched_peer_readers() < 1) {
      return false;
    }
  }
  return status_writer.matched_peer_readers() >= (o.recorder ? 1 : 0) && vs_reader.matched_writers() >= 1 &&
         md_reader.matched_writers() >= 1 && ws_reader.matched_writers() >= o.wheel_writers;
}

std::string AllocatorEndpoints::pending(const ServiceOptions& o) const {
  std::string s;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (cmd_writers[w].matched_peer_readers() < 1) {
      s += fmt::format(" {} reader (wheel {});", wheel_command_topic_name(w), kWheelNames[w]);
    }
  }
  if (status_writer.matched_peer_readers() < (o.recorder ? 1 : 0)) {
    s += " AllocatorStatus reader (recorder);";
  }
  if (vs_reader.matched_writers() < 1) {
    s += " VehicleState writer (plant);";
  }
  if (md_reader.matched_writers() < 1) {
    s += " MotionDemand writer (motion);";
  }
  if (ws_reader.matched_writers() < o.wheel_writers) {
    s += fmt::format(" WheelState writers: {} of {};", ws_reader.matched_writers(), o.wheel_writers);
  }
  return s.empty() ? "nothing" : s;
}

void AllocatorEndpoints::write_commands(const PerWheel<WheelCommandIn>& commands, std::uint64_t k,
                                        std::int64_t stamp_ns, const PerWheel<ev4wd_WheelState>& states,
                                        RateLimitedLog& log) {
  for (std::size_t w = 0; w < kWheels; ++w) {
    ev4wd_WheelCommand c = to_idl(commands[w], w, k);
    c.stamp_ns = stamp_ns;
    c.state_stamp_ns = states[w].stamp_ns;
    write_logged(cmd_writers[w], c, log);
  }
  for (auto& wr : cmd_writers) {
    wr.flush();
  }
}

void AllocatorEndpoints::write_status(const ev4wd_AllocatorStatus& st, std::uint64_t k, std::uint64_t steps,
                                      RateLimitedLog& log) {
  write_logged(status_writer, st, log);
  if ((k + 1) % kTelemetryBatch == 0 || k + 1 >= steps) {
    status_writer.flush();
  }
}

}  // namespace ev4wd::svc

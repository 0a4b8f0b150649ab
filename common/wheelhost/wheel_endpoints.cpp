#include "wheelhost/wheel_endpoints.hpp"

namespace ev4wd::svc {

WheelEndpoints::WheelEndpoints(ServiceShell& shell, WheelHost& host, bool one_writer)
    : ws_topic(shell.participant(), shell.clock()),
      vs_topic(shell.participant(), shell.clock()),
      vs_reader(shell.participant(), vs_topic) {
  std::vector<std::size_t> hosted;
  for (std::size_t i = 0; i < host.size(); ++i) {
    hosted.push_back(host.drive(i).wheel);
  }
  if (one_writer) {
    // One keyed writer for every hosted wheel: the states of a step travel in one packet per reader.
    shared_writer = dds::Writer<ev4wd_WheelState>(shell.participant(), ws_topic,
                                                  recorded_writer_spec(dds::TopicKind::kWheelState, shell.clock()),
                                                  WheelHost::identity(hosted));
  }
  for (std::size_t i = 0; i < host.size(); ++i) {
    auto& h = wheels.emplace_back(std::make_unique<HostedWheel>(host.drive(i), i, shell));
    if (one_writer) {
      h->state_writer = &shared_writer;
    } else {
      h->own_writer = dds::Writer<ev4wd_WheelState>(shell.participant(), ws_topic,
                                                    recorded_writer_spec(dds::TopicKind::kWheelState, shell.clock()),
                                                    wheel_identity(h->w));
    }
  }
}

bool WheelEndpoints::matched(const ServiceOptions& o) const {
  if (vs_reader.matched_writers() < 1) {
    return false;
  }
  for (const auto& h : wheels) {
    if (h->cmd_reader.matched_writers() < 1 || h->state_writer->matched_peer_readers() < 2 + (o.recorder ? 1 : 0)) {
      return false;
    }
  }
  return true;
}

std::string WheelEndpoints::pending(const ServiceOptions& o) const {
  std::string s;
  if (vs_reader.matched_writers() < 1) {
    s += " VehicleState writer (plant);";
  }
  for (const auto& h : wheels) {
    if (h->cmd_reader.matched_writers() < 1) {
      s += fmt::format(" {} writer (allocator);", wheel_command_topic_name(h->w));
    }
    const int need = 2 + (o.recorder ? 1 : 0);
    if (h->state_writer->matched_peer_readers() < need) {
      s += fmt::format(" WheelState {} readers: {} of {} (allocator, plant{});", kWheelNames[h->w],
                       h->state_writer->matched_peer_readers(), need, o.recorder ? ", recorder" : "");
    }
  }
  return s.empty() ? "nothing" : s;
}

void WheelEndpoints::flush_states() {
  for (auto& h : wheels) {
    h->state_writer->flush();
  }
}

void WheelEndpoints::attach_commands(const dds::DataListener& listener) const {
  for (const auto& h : wheels) {
    listener.attach(h->cmd_reader);
  }
}

void WheelEndpoints::detach_commands() const {
  for (const auto& h : wheels) {
    dds::DataListener::detach(h->cmd_reader);
  }
}

}  // namespace ev4wd::svc

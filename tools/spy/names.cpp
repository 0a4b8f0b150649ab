// The spy's words: the groups of topics it watches, the names of bits, roles, states, commands, modes and
// liveliness, the wheels' liveness from the writers; a step stream's counts (gaps, losses, steps backwards).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <stdexcept>

#include "alloc/status_bits.hpp"
#include "core/names.hpp"
#include "runtime/shell.hpp"
#include "spy.hpp"

namespace ev4wd::spy {

std::vector<std::string> Groups::names() const {
  std::vector<std::string> out;
  for (std::size_t g = 0; g < kGroups; ++g) {
    if (on[g]) {
      out.emplace_back(kGroupNames[g]);
    }
  }
  return out;
}

Groups parse_groups(const std::vector<std::string>& entries) {
  Groups g;
  if (entries.empty()) {
    return g;
  }
  g.on.fill(false);
  for (const std::string& e : entries) {
    if (e == "all") {
      g.on.fill(true);
      continue;
    }
    const auto it = std::find(kGroupNames.begin(), kGroupNames.end(), e);
    if (it == kGroupNames.end()) {
      std::string valid = "all";
      for (const auto n : kGroupNames) {
        valid += ", " + std::string(n);
      }
      throw std::invalid_argument("--topics: unknown topic group '" + e + "' (valid: " + valid + ")");
    }
    g.on[static_cast<std::size_t>(it - kGroupNames.begin())] = true;
  }
  return g;
}

Groups filter_groups(const Groups& groups, const Filters& filters) {
  using dds::TopicTraits;
  auto match = [&](const char* topic, const dds_topic_descriptor_t* d) { return filters.match(topic, d->m_typename); };
  Groups out = groups;
  auto set = [&](Group g, bool m) { out.on[static_cast<std::size_t>(g)] = groups.has(g) && m; };
  set(Group::kStatus, match(TopicTraits<ev4wd_ServiceStatus>::kName, TopicTraits<ev4wd_ServiceStatus>::descriptor()));
  set(Group::kRun, match(TopicTraits<ev4wd_RunControl>::kName, TopicTraits<ev4wd_RunControl>::descriptor()));
  set(Group::kWheelState, match(TopicTraits<ev4wd_WheelState>::kName, TopicTraits<ev4wd_WheelState>::descriptor()));
  bool any_command = false;
  for (std::size_t w = 0; w < kWheels; ++w) {
    any_command =
        any_command || match(svc::wheel_command_topic_name(w).c_str(), TopicTraits<ev4wd_WheelCommand>::descriptor());
  }
  set(Group::kWheelCommand, any_command);
  set(Group::kVehicle, match(TopicTraits<ev4wd_VehicleState>::kName, TopicTraits<ev4wd_VehicleState>::descriptor()));
  set(Group::kDemand, match(TopicTraits<ev4wd_MotionDemand>::kName, TopicTraits<ev4wd_MotionDemand>::descriptor()));
  set(Group::kAllocator,
      match(TopicTraits<ev4wd_AllocatorStatus>::kName, TopicTraits<ev4wd_AllocatorStatus>::descriptor()));
  set(Group::kPlantStep, match(TopicTraits<ev4wd_PlantStep>::kName, TopicTraits<ev4wd_PlantStep>::descriptor()));
  return out;
}

std::vector<std::string> alloc_status_names(std::uint32_t status) {
  return status_bit_names(status, kAllocatorStatusBits);
}

std::vector<std::string> wheel_health_names(std::uint32_t health) {
  return status_bit_names(health, kWheelHealthBits);
}

std::string join_names(const std::vector<std::string>& names, std::string_view none) {
  if (names.empty()) {
    return std::string(none);
  }
  std::string s;
  for (const auto& n : names) {
    s += (s.empty() ? "" : "|") + n;
  }
  return s;
}

std::string role_name(ev4wd_ServiceRole role) {
  return svc::role_name(role);
}

namespace {

/// The name of `value` in `table`, or "<what> N" for a value the table does not name (a newer peer's).
template <typename E, std::size_t N>
std::string named(const std::array<NamedValue<E>, N>& table, E value, std::string_view what) {
  const std::string_view name = name_of(table, value);
  return name.empty() ? fmt::format("{} {}", what, static_cast<int>(value)) : std::string(name);
}

}  // namespace

std::string state_name(ev4wd_ServiceState state) {
  constexpr std::array<NamedValue<ev4wd_ServiceState>, 5> kStates{{{ev4wd_SERVICE_STARTING, "STARTING"},
                                                                   {ev4wd_SERVICE_READY, "READY"},
                                                                   {ev4wd_SERVICE_RUNNING, "RUNNING"},
                                                                   {ev4wd_SERVICE_DONE, "DONE"},
                                                                   {ev4wd_SERVICE_FAULT, "FAULT"}}};
  return named(kStates, state, "state");
}

std::string command_name(ev4wd_RunCommand command) {
  constexpr std::array<NamedValue<ev4wd_RunCommand>, 3> kCommands{
      {{ev4wd_RUN_PREPARE, "RUN_PREPARE"}, {ev4wd_RUN_START, "RUN_START"}, {ev4wd_RUN_STOP, "RUN_STOP"}}};
  return named(kCommands, command, "command");
}

std::string clock_name(ev4wd_ClockMode clock) {
  constexpr std::array<NamedValue<ev4wd_ClockMode>, 2> kClocks{
      {{ev4wd_LOCKSTEP_CLOCK, "lockstep"}, {ev4wd_REALTIME_CLOCK, "realtime"}}};
  return named(kClocks, clock, "clock");
}

std::string mode_name(ev4wd_CommandMode mode) {
  return named(svc::kCommandModeNames, mode, "mode");
}

std::string liveliness_name(const dds::WriterInfo& writer) {
  return writer.alive ? "alive" : writer.matched ? "lost" : "gone";
}

WheelLiveness wheel_liveness(std::span<const dds::WriterInfo> writers) {
  WheelLiveness out;
  for (const dds::WriterInfo& info : writers) {
    const std::uint32_t named = svc::wheels_in_identity(info.identity_view());
    out.known |= named;
    out.alive |= info.alive ? named : 0U;
    out.lost |= !info.alive && info.matched ? named : 0U;
  }
  out.lost &= ~out.alive;  // a restarted wheel: its new writer is alive, the old one's lease expired
  return out;
}

StreamCounts& StreamCounts::operator+=(const StreamCounts& o) {
  samples += o.samples;
  gaps += o.gaps;
  lost += o.lost;
  backwards += o.backwards;
  invalid += o.invalid;
  return *this;
}

void StepStream::valid(std::uint64_t step, int64_t now_ns) noexcept {
  StreamCounts d{};
  d.samples = 1;
  if (seen_) {
    if (step > last_step_ + 1) {
      d.gaps = 1;
      d.lost = step - last_step_ - 1;
    } else if (step <= last_step_) {
      d.backwards = 1;
    }
  }
  if (!seen_) {
    first_step_ = step;
  }
  seen_ = true;
  last_step_ = step;
  last_rx_ns_ = now_ns;
  interval_ += d;
  total_ += d;
}

void StepStream::invalid(int64_t now_ns) noexcept {
  ++interval_.invalid;
  ++total_.invalid;
  last_rx_ns_ = now_ns;
}

StreamCounts StepStream::take_interval() noexcept {
  const StreamCounts c = interval_;
  interval_ = StreamCounts{};
  return c;
}

}  // namespace ev4wd::spy

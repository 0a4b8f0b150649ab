#include "observers.hpp"

#include <dirent.h>

#include <cmath>

#include "control/wheel_fault.hpp"

namespace ev4wd::chaos {
namespace {

std::string role_key(ev4wd_ServiceRole role, std::uint16_t index) {
  static const char* names[] = {"plant", "motion", "allocator", "wheel", "tool"};
  return std::string(role <= ev4wd_ROLE_TOOL ? names[role] : "?") + "/" + std::to_string(index);
}

long rss_kb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("VmRSS:", 0) == 0) {
      return std::strtol(line.c_str() + 6, nullptr, 10);
    }
  }
  return -1;
}

long fd_count(pid_t pid) {
  DIR* d = opendir(("/proc/" + std::to_string(pid) + "/fd").c_str());
  if (d == nullptr) {
    return -1;
  }
  long n = 0;
  while (const dirent* e = readdir(d)) {
    n += e->d_name[0] != '.' ? 1 : 0;
  }
  closedir(d);
  return n;
}

dds::QosSpec with_depth(dds::QosSpec q, std::int32_t depth, bool no_deadline) {
  q.history_depth = depth;
  if (no_deadline) {
    q.deadline_ns = DDS_INFINITY;
  }
  return q;
}

}  // namespace

double load_average() {
  std::ifstream f("/proc/loadavg");
  double v = -1.0;
  f >> v;
  return v;
}

Observers::Observers(CampaignState& state, int domain)
    : st_(state),
      participant_(dds::make_participant(domain, "", "chaos")),
      run_topic_(participant_, dds::Clock::kRealtime),
      status_topic_(participant_, dds::Clock::kRealtime),
      as_topic_(participant_, dds::Clock::kRealtime),
      ws_topic_(participant_, dds::Clock::kRealtime),
      run_reader_(participant_, run_topic_),
      status_reader_(participant_, status_topic_, with_depth(status_topic_.spec(), 64, false)),
      // every sample between two polls (1 kHz, polled every ms; bounded memory)
      as_reader_(participant_, as_topic_, with_depth(as_topic_.spec(), 2000, true)),
      ws_reader_(participant_, ws_topic_, with_depth(ws_topic_.spec(), 500, true)) {}

void Observers::poll(int64_t now) {
  take_run_control(now);
  take_service_status(now);
  take_allocator_status();
  take_wheel_states();
}

nlohmann::json Observers::allocator_last_status() const {
  return have_as_ ? nlohmann::json{{"step", last_as_.step}, {"stamp_ns", last_as_.stamp_ns}} : nlohmann::json(nullptr);
}

void Observers::take_run_control(int64_t now) {
  ev4wd_RunControl rc{};
  while (run_reader_.take_one(rc) == 1) {
    if (!st_.ro.attach && (st_.own_run_id == 0 || rc.run_id != st_.own_run_id)) {
      continue;  // another system's run (or ours before any of our services spoke: they speak long before it)
    }
    if (rc.command == ev4wd_RUN_START && rc.run_id != st_.run_id) {
      st_.run_id = rc.run_id;
      st_.epoch = rc.stamp_ns;
      st_.dt = rc.dt_s > 0.0 ? rc.dt_s : 1e-3;
      st_.last_step = rc.last_step;
      if (rc.clock != ev4wd_REALTIME_CLOCK) {
        spdlog::error("the run is lockstep: ev4wd-chaos needs a real-time run (--mode realtime)");
      }
      st_.event({{"event", "run_start"},
                 {"run_id", fmt::format("{:016x}", st_.run_id)},
                 {"epoch_mono_ns", st_.epoch},
                 {"dt_s", st_.dt},
                 {"last_step", st_.last_step},
                 {"step", 0}},
                st_.epoch);
    } else if (rc.command == ev4wd_RUN_STOP && rc.run_id == st_.run_id && !st_.stop_seen && st_.run_id != 0) {
      st_.stop_seen = true;
      st_.event({{"event", "run_stop"}}, now);
    }
  }
}

void Observers::take_service_status(int64_t now) {
  ev4wd_ServiceStatus s{};
  while (status_reader_.take_one(s) == 1) {
    if (!st_.in_group(static_cast<pid_t>(s.pid))) {
      ++st_.foreign_status;
      continue;
    }
    if (!st_.ro.attach && st_.own_run_id == 0) {
      st_.own_run_id = s.run_id;
    }
    if (st_.run_id != 0 && s.run_id != st_.run_id) {
      continue;
    }
    const std::string key = role_key(s.role, s.index);
    auto it = st_.status.find(key);
    if (it != st_.status.end() && it->second.pid != s.pid && s.pid != 0) {
      st_.event({{"event", "new_process"},
                 {"service", key},
                 {"target", target_of_key(key)},
                 {"pid", s.pid},
                 {"previous_pid", it->second.pid},
                 {"joined_at_step", s.joined_at_step}},
                now);
    }
    if (it != st_.status.end() && s.state != it->second.state &&
        (s.state == ev4wd_SERVICE_FAULT || s.state == ev4wd_SERVICE_DONE)) {
      st_.event({{"event", s.state == ev4wd_SERVICE_FAULT ? "service_fault" : "service_done"},
                 {"service", key},
                 {"pid", s.pid},
                 {"fault_code", s.fault_code},
                 {"last_step_done", s.last_step_done}},
                now);
    }
    st_.status[key] = s;
    st_.track(static_cast<pid_t>(s.pid), key, false);
    if (key == "tool/0" && (s.state == ev4wd_SERVICE_DONE || s.state == ev4wd_SERVICE_FAULT) && st_.run_id != 0) {
      st_.recorder_done = true;
    }
  }
}

void Observers::take_allocator_status() {
  ev4wd_AllocatorStatus a{};
  while (as_reader_.take_one(a) == 1) {
    ++allocator_samples_;
    const std::uint32_t mask = a.wheels_alive_mask & 0xFU;
    if (!have_as_) {
      prev_mask_ = 0xFU;
    }
    for (std::size_t w = 0; w < kWheels; ++w) {
      const std::uint32_t bit = 1U << w;
      if ((prev_mask_ & bit) != (mask & bit)) {
        st_.event({{"event", (mask & bit) != 0 ? "readmitted" : "excluded"},
                   {"target", "wheel-" + std::string(kWheelNames[w])},
                   {"service", "wheel/" + std::to_string(w)},
                   {"step", a.step},
                   {"sample_stamp_ns", a.stamp_ns},
                   {"wheels_allocated", mask}},
                  a.stamp_ns);
      }
    }
    prev_mask_ = mask;
    have_as_ = true;
    last_as_ = a;
  }
}

void Observers::take_wheel_states() {
  ev4wd_WheelState ws{};
  while (ws_reader_.take_one(ws) == 1) {
    if (ws.wheel >= kWheels) {
      continue;
    }
    const std::size_t w = ws.wheel;
    // A wheel's event: its name, service, torque, step and stamp, and what the event adds.
    const auto wheel_event = [&](const char* name, const nlohmann::json& extra) {
      nlohmann::json e{{"event", name},
                       {"target", "wheel-" + std::string(kWheelNames[w])},
                       {"service", "wheel/" + std::to_string(w)},
                       {"torque_nm", ws.torque_nm},
                       {"step", ws.step},
                       {"sample_stamp_ns", ws.stamp_ns}};
      e.update(extra);
      st_.event(std::move(e), ws.stamp_ns);
    };
    constexpr std::uint32_t kSelf = wheel_health::kTorqueLost | wheel_health::kTorqueStuck | wheel_health::kDerated |
                                    wheel_health::kDeratePercentMask;
    const std::uint32_t h = ws.health & kSelf;
    if (h != (prev_health_[w] & kSelf)) {
      wheel_event(h != 0 ? "wheel_reported" : "wheel_cleared", {{"health", ws.health}});
    }
    const bool is_stale = (ws.health & wheel_health::kCommandStale) != 0;
    if (is_stale && !stale_[w] && ws.step > 0) {
      wheel_event(
          "wheel_safe_state",
          {{"last_allocator_status_step", have_as_ ? nlohmann::json(last_as_.step) : nlohmann::json(nullptr)},
           {"last_allocator_status_stamp_ns", have_as_ ? nlohmann::json(last_as_.stamp_ns) : nlohmann::json(nullptr)}});
      zero_logged_[w] = false;
    }
    if (!is_stale && stale_[w]) {
      // out of the safe state: a fresh command is applied again (after a stop of the allocator, its resumption)
      wheel_event("wheel_commanded", nlohmann::json::object());
    }
    if (is_stale && !zero_logged_[w] && std::abs(ws.torque_nm) < 0.5) {
      zero_logged_[w] = true;
      wheel_event("wheel_zero_torque", nlohmann::json::object());
    }
    stale_[w] = is_stale;
    prev_health_[w] = ws.health;
  }
}

ResourceSampler::ResourceSampler(CampaignState& state, const std::string& csv_path)
    : st_(state), csv_(csv_path, std::ios::trunc) {
  csv_ << "t_s,pid,service,rss_kb,fds\n";
}

void ResourceSampler::sample(int64_t now) {
  const int64_t epoch = st_.epoch;
  for (auto& [pid, p] : st_.procs) {
    if (p.gone) {
      continue;
    }
    if (!launch::process_alive(pid)) {
      p.gone = true;
      p.gone_ns = now;
      const bool ours = p.signalled;
      const bool ended = st_.stop_seen || st_.recorder_done;
      nlohmann::json e = {{"event", ours ? "exit" : (ended ? "exit_at_end" : "vanished")},
                          {"pid", pid},
                          {"service", p.service},
                          {"target", target_of_key(p.service)}};
      if (!ours && !ended) {
        spdlog::warn("{} (pid {}) disappeared without a fault sent to it", p.service, pid);
      }
      st_.event(e, now);
      continue;
    }
    const long rss = rss_kb(pid);
    const long fds = fd_count(pid);
    if (rss < 0) {
      continue;
    }
    if (p.samples == 0) {
      p.rss_first = rss;
      p.fd_first = fds;
      p.first_ns = now;
    }
    if (p.rss_base < 0 && epoch > 0 && now - p.first_ns >= 2'000'000'000 && now - epoch >= 5'000'000'000) {
      p.rss_base = rss;
      p.fd_base = fds;
      p.base_ns = now;
    }
    p.rss_last = rss;
    p.fd_last = fds;
    p.last_ns = now;
    p.rss_max = std::max(p.rss_max, rss);
    p.fd_max = std::max(p.fd_max, fds);
    ++p.samples;
    csv_ << fmt::format("{:.3f},{},{},{},{}\n", epoch > 0 ? static_cast<double>(now - epoch) * 1e-9 : 0.0, pid,
                        p.service, rss, fds);
  }
}

}  // namespace ev4wd::chaos

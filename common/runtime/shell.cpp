#include "runtime/shell.hpp"

#include <unistd.h>

#include <array>
#include <cmath>
#include <thread>

#include "core/names.hpp"

namespace ev4wd::svc {

ServiceShell::ServiceShell(std::string name, ev4wd_ServiceRole role, std::vector<std::uint16_t> indices,
                           const ServiceOptions& o)
    : name_(std::move(name)),
      role_(role),
      indices_(std::move(indices)),
      clock_(lockstep(o) ? dds::Clock::kLockstep : dds::Clock::kRealtime),
      participant_(dds::make_participant(o.domain_id, o.security_dir, security_identity(role, indices_))),
      status_topic_(participant_, clock_),
      run_topic_(participant_, clock_),
      status_writer_(participant_, status_topic_, name_),
      run_reader_(participant_, run_topic_),
      run_id_(o.run_id) {}

std::string role_name(ev4wd_ServiceRole role) {
  constexpr std::array<NamedValue<ev4wd_ServiceRole>, 5> kRoles{{{ev4wd_ROLE_PLANT, "plant"},
                                                                 {ev4wd_ROLE_MOTION, "motion"},
                                                                 {ev4wd_ROLE_ALLOCATOR, "allocator"},
                                                                 {ev4wd_ROLE_WHEEL, "wheel"},
                                                                 {ev4wd_ROLE_TOOL, "tool"}}};
  const std::string_view name = name_of(kRoles, role);
  return name.empty() ? "role " + std::to_string(static_cast<int>(role)) : std::string(name);
}

std::string security_identity(ev4wd_ServiceRole role, const std::vector<std::uint16_t>& indices) {
  if (role == ev4wd_ROLE_WHEEL) {
    return indices.size() == 1 && indices[0] < kWheels ? "wheel-" + std::string(kWheelNames[indices[0]]) : "wheels";
  }
  return role == ev4wd_ROLE_TOOL ? "recorder" : role_name(role);
}

namespace {
void write_status(dds::Writer<ev4wd_ServiceStatus>& writer, const ev4wd_ServiceStatus& s) {
  const dds_return_t rc = writer.write(s);
  if (rc < 0) {
    spdlog::warn("ServiceStatus write failed: {}", dds::retcode_name(rc));
  }
}
}  // namespace

void ServiceShell::write_statuses(std::uint32_t waiting_for) {
  for (const std::uint16_t index : indices_) {
    ev4wd_ServiceStatus s{};
    s.role = role_;
    s.index = index;
    s.run_id = run_id_;
    s.stamp_ns = now_ns();
    s.state = state_;
    s.last_step_done = last_step_;
    s.fault_code = fault_code_;
    s.waiting_for = waiting_for;
    s.joined_at_step = joined_at_step_;
    s.pid = static_cast<std::int32_t>(getpid());
    write_status(status_writer_, s);
  }
  status_writer_.flush();
}

void ServiceShell::publish(ev4wd_ServiceState state, std::uint64_t last_step_done, std::uint32_t fault_code) {
  std::lock_guard lock(publish_mutex_);
  state_ = state;
  fault_code_ = fault_code;
  last_step_ = last_step_done;
  write_statuses(0);
}

void ServiceShell::heartbeat(std::uint64_t last_step_done, std::uint32_t waiting_for) {
  std::lock_guard lock(publish_mutex_);
  last_step_ = std::max<std::uint64_t>(last_step_, last_step_done);
  write_statuses(waiting_for);  // a heartbeat repeats the state: FAULT and DONE stay
}

void ServiceShell::stay_until_released() {
  int64_t unmatched_since = 0;
  while (!dds::ShutdownSignal::wait_for(std::chrono::milliseconds(100))) {
    const bool launcher = run_reader_.matched_writers() > 0;
    run_writer_seen_ = run_writer_seen_ || launcher;
    if (!run_writer_seen_ || launcher) {
      unmatched_since = 0;
      continue;
    }
    if (unmatched_since == 0) {
      unmatched_since = now_ns();
    } else if (now_ns() - unmatched_since > 1'000'000'000) {
      spdlog::info("the launcher is gone: exiting");
      return;
    }
  }
}

Heartbeat::Heartbeat(ServiceShell& shell, std::function<std::uint64_t()> step,
                     std::function<std::uint32_t()> waiting_for, std::chrono::milliseconds period) {
  thread_ = std::thread([this, &shell, step = std::move(step), waiting_for = std::move(waiting_for), period] {
    std::unique_lock lock(mutex_);
    while (!cv_.wait_for(lock, period, [this] { return stop_; })) {
      lock.unlock();
      shell.heartbeat(step(), waiting_for());
      lock.lock();
    }
  });
}

void Heartbeat::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
}

namespace waiting {
std::string describe(std::uint32_t mask) {
  static constexpr std::array<const char*, 5> kNames{"VehicleState", "MotionDemand", "AllocatorStatus", "PlantStep",
                                                     "WheelCommand"};
  std::string s;
  for (std::size_t b = 0; b < kNames.size(); ++b) {
    if (((mask >> b) & 1U) != 0) {
      s += (s.empty() ? "" : ", ") + std::string(kNames[b]);
    }
  }
  for (std::size_t w = 0; w < kWheels; ++w) {
    if ((mask & (kWheelState0 << w)) != 0) {
      s += (s.empty() ? "" : ", ") + std::string("WheelState ") + std::string(kWheelNames[w]);
    }
  }
  return s.empty() ? "nothing" : s;
}
}  // namespace waiting

bool ServiceShell::poll_run_control(ev4wd_RunControl* out) {
  ev4wd_RunControl rc{};
  bool got = false;
  while (run_reader_.take_one(rc) == 1) {
    if (run_id_ != 0 && rc.run_id != run_id_) {
      ++foreign_run_control_;
      log_.warn("RunControl of another run ({:016x}; this run is {:016x}) ignored", rc.run_id, run_id_);
      continue;
    }
    if (rc.command == ev4wd_RUN_STOP) {
      stop_ = true;
    }
    if (out != nullptr && rc.command == ev4wd_RUN_START) {
      *out = rc;
      got = true;
    }
  }
  return got;
}

bool ServiceShell::stop_requested() {
  poll_run_control(nullptr);
  return stop_ || dds::ShutdownSignal::requested();
}

bool ServiceShell::wait_for_start(const std::function<bool()>& matched, ev4wd_RunControl& start, double timeout_s,
                                  const std::function<std::string()>& pending) {
  publish(ev4wd_SERVICE_STARTING, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(timeout_s);
  bool ready = false;
  int64_t last_beat = now_ns();
  int64_t last_pending_log = now_ns();
  while (std::chrono::steady_clock::now() < deadline) {
    if (dds::ShutdownSignal::requested()) {
      return false;
    }
    if (!ready && matched()) {
      ready = true;
      publish(ev4wd_SERVICE_READY, 0);
      spdlog::info("discovery complete after {:.0f} ms: READY",
                   std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    if (ready && poll_run_control(&start)) {
      run_id_ = start.run_id;
      return true;
    }
    if (now_ns() - last_beat > 1'000'000'000) {
      last_beat = now_ns();
      publish(state_, 0);  // the launcher sees we are alive
    }
    if (!ready && pending && now_ns() - last_pending_log > 5'000'000'000) {
      last_pending_log = now_ns();
      spdlog::warn("discovery not complete after {:.0f} s: waiting for {}",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), pending());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  spdlog::error("no {} after {:.0f} s{}", ready ? "RUN_START" : "complete discovery", timeout_s,
                !ready && pending ? "; waiting for " + pending() : std::string());
  return false;
}

bool ServiceShell::wait_until(const std::function<bool()>& done) {
  while (!done()) {
    if (stop_requested()) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void select_transport(const ServiceOptions& o) {
  const dds::TransportChoice c =
      dds::use_transport(dds::parse_transport(o.transport), !o.security_dir.empty(), /*roudi_wait_s=*/2.0);
  if (!c.reason.empty()) {
    spdlog::warn("--transport shm refused: {}; falling back to udp", c.reason);
  } else if (c.used == dds::Transport::kShm) {
    spdlog::info("transport shm: Cyclone DDS over iceoryx (RouDi on {})", dds::roudi_socket());
  }
}

dds::QosSpec recorded_writer_spec(dds::TopicKind kind, dds::Clock clock) {
  dds::QosSpec s = dds::qos_spec(kind, clock);
  s.history_depth = kRecordedWriterDepth;
  return s;
}

std::string wheel_command_topic_name(std::size_t wheel) {
  return std::string("ev4wd_WheelCommand_") + std::string(kWheelNames[wheel]);
}

int finish_run(ServiceShell& shell, RunOutcome run, std::uint64_t step, std::uint64_t rejected_inputs, bool fault) {
  if (run == RunOutcome::kNotStarted) {
    return dds::ShutdownSignal::requested() ? 0 : 1;
  }
  const bool complete = run == RunOutcome::kComplete;
  shell.publish(fault ? ev4wd_SERVICE_FAULT : (complete ? ev4wd_SERVICE_DONE : ev4wd_SERVICE_RUNNING), step,
                fault ? 1U : 0U);
  spdlog::info("{} after {} steps; {} inputs rejected", complete ? "done" : "stopped", step, rejected_inputs);
  shell.stay_until_released();
  return 0;
}

std::string wheel_identity(std::size_t wheel) {
  return std::string("wheel=") + std::string(kWheelNames[wheel]);
}

std::uint32_t wheels_in_identity(std::string_view identity) {
  if (identity.substr(0, 6) != "wheel=") {
    return 0;
  }
  std::uint32_t mask = 0;
  std::string_view rest = identity.substr(6);
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view name = rest.substr(0, comma);
    for (std::size_t w = 0; w < kWheels; ++w) {
      mask |= name == kWheelNames[w] ? (1U << w) : 0U;
    }
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  }
  return mask;
}

std::uint32_t WheelLiveliness::mask() const {
  const std::uint64_t g = monitor_.generation();
  if (g == generation_) {
    return mask_;
  }
  const std::size_t n = monitor_.snapshot(snapshot_);
  std::uint32_t mask = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (snapshot_[i].alive) {
      mask |= wheels_in_identity(snapshot_[i].identity_view());
    }
  }
  mask_ = mask;
  generation_ = g;
  return mask;
}

std::string wheel_list(std::uint32_t mask) {
  std::string s;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (((mask >> w) & 1U) != 0) {
      s += (s.empty() ? "" : ",") + std::string(kWheelNames[w]);
    }
  }
  return s.empty() ? "none" : s;
}

namespace {
template <std::size_t N>
bool finite_array(const double (&a)[N]) {
  for (const double v : a) {
    if (!std::isfinite(v)) {
      return false;
    }
  }
  return true;
}
}  // namespace

bool valid(const ev4wd_VehicleState& s) {
  return all_finite(s.t_s, s.x_m, s.y_m, s.yaw_rad, s.vx_m_s, s.vy_m_s, s.yaw_rate_rad_s, s.ax_m_s2, s.ay_m_s2,
                    s.steer_rad) &&
         finite_array(s.omega_rad_s) && finite_array(s.fz_n) && finite_array(s.fx_n) && finite_array(s.fy_n) &&
         finite_array(s.slip_ratio) && finite_array(s.slip_angle_rad);
}

bool valid(const ev4wd_MotionDemand& s) {
  return all_finite(s.fx_total_n, s.mz_nm, s.vx_ref_m_s, s.yaw_rate_ref_rad_s, s.steer_rad);
}

bool valid(const ev4wd_WheelState& s) {
  return s.wheel < kWheels &&
         all_finite(s.i_d_a, s.i_q_a, s.i_dt_a, s.i_qt_a, s.torque_nm, s.omega_m_rad_s, s.p_in_w, s.p_copper_w,
                    s.p_iron_w, s.p_series_w, s.torque_max_nm, s.torque_min_nm, s.u_d_v, s.u_q_v, s.e_in_j,
                    s.e_copper_j, s.e_series_j, s.e_iron_j, s.e_mech_j, s.e_magnetic_change_j, s.loop_latency_us);
}

bool valid(const ev4wd_WheelCommand& s) {
  const bool mode_ok = s.mode == ev4wd_MODE_TORQUE || s.mode == ev4wd_MODE_VOLTAGE || s.mode == ev4wd_MODE_SAFE;
  return s.wheel < kWheels && mode_ok && all_finite(s.torque_nm, s.u_d_v, s.u_q_v);
}

bool valid(const ev4wd_AllocatorStatus& s) {
  return all_finite(s.solve_time_us, s.fx_unallocated_n, s.mz_unallocated_nm, s.loop_latency_us) &&
         finite_array(s.torque_planned_nm);
}

bool valid(const ev4wd_PlantStep& s) {
  return finite_array(s.fz_n) && finite_array(s.fx_n) && finite_array(s.fy_n) && finite_array(s.slip_ratio) &&
         finite_array(s.slip_angle_rad) &&
         all_finite(s.e_drive_j, s.e_slip_long_j, s.e_slip_lat_j, s.e_drag_j, s.e_rolling_j, s.kinetic_after_j,
                    s.kinetic_start_j);
}

}  // namespace ev4wd::svc

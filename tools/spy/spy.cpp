#include "spy.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "alloc/status_bits.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::spy {

namespace {

/// Takes every sample waiting in `reader` and hands each valid one (with its info) to `on_sample`.
template <typename T, typename F>
void drain(dds::Reader<T>& reader, std::uint64_t& errors, F&& on_sample) noexcept {
  if (!reader.valid()) {
    return;
  }
  static constexpr std::size_t kBatch = 64;
  std::array<T, kBatch> samples;
  std::array<dds_sample_info_t, kBatch> infos;
  // Bounded: a writer faster than the spy can take must not keep it in here forever.
  for (int round = 0; round < 1000; ++round) {
    const dds_return_t n = reader.take(samples, infos);
    if (n < 0) {
      ++errors;
      return;
    }
    for (dds_return_t i = 0; i < n; ++i) {
      if (infos[static_cast<std::size_t>(i)].valid_data) {
        on_sample(samples[static_cast<std::size_t>(i)], infos[static_cast<std::size_t>(i)]);
      }
    }
    if (static_cast<std::size_t>(n) < kBatch) {
      return;
    }
  }
}

/// Writers matched by `reader`; 0 when it does not exist (not subscribed) or on an error.
template <typename T>
dds_return_t writers_of(const dds::Reader<T>& reader) noexcept {
  return reader.valid() ? std::max<dds_return_t>(0, reader.matched_writers()) : 0;
}

double age_ms(int64_t now_ns, int64_t then_ns) {
  return static_cast<double>(now_ns - then_ns) * 1e-6;
}

std::string wheel_mask_names(std::uint32_t mask) {
  return svc::wheel_list(mask);
}

}  // namespace

dds::QosSpec observer_spec(dds::TopicKind kind) {
  dds::QosSpec s = dds::qos_spec(kind, dds::Clock::kLockstep);
  s.deadline_ns = DDS_INFINITY;
  s.liveliness_lease_ns = DDS_INFINITY;
  if (kind == dds::TopicKind::kRunControl || kind == dds::TopicKind::kServiceStatus) {
    s.reliable = true;
    s.transient_local = true;
    s.history_depth = kObserverControlDepth;
  } else {
    s.reliable = false;
    s.transient_local = false;
    s.history_depth = kObserverDepth;
  }
  return s;
}

Spy::Spy(const dds::Participant& participant, const Groups& groups, Subscribe subscribe)
    : participant_(participant),
      groups_(groups),
      follow_runs_(subscribe == Subscribe::kRun && groups.has(Group::kRun)) {
  using dds::TopicKind;
  auto spec = [](TopicKind k) { return observer_spec(k); };
  run_seen_.reserve(kRunSeenMax);  // poll() never allocates for it
  if (groups_.has(Group::kStatus)) {
    status_topic_ = dds::Topic<ev4wd_ServiceStatus>(participant, spec(TopicKind::kServiceStatus));
    status_reader_ = dds::Reader<ev4wd_ServiceStatus>(participant, status_topic_);
    status_monitor_.emplace(status_reader_);
  }
  if (groups_.has(Group::kRun)) {
    run_topic_ = dds::Topic<ev4wd_RunControl>(participant, spec(TopicKind::kRunControl));
    run_reader_ = dds::Reader<ev4wd_RunControl>(participant, run_topic_);
  }
  if (groups_.has(Group::kWheelState)) {
    ws_topic_ = dds::Topic<ev4wd_WheelState>(participant, spec(TopicKind::kWheelState));
  }
  if (groups_.has(Group::kWheelCommand)) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      cmd_topics_[w] = dds::Topic<ev4wd_WheelCommand>(participant, spec(TopicKind::kWheelCommand),
                                                      svc::wheel_command_topic_name(w).c_str());
    }
  }
  if (groups_.has(Group::kVehicle)) {
    vs_topic_ = dds::Topic<ev4wd_VehicleState>(participant, spec(TopicKind::kVehicleState));
  }
  if (groups_.has(Group::kDemand)) {
    md_topic_ = dds::Topic<ev4wd_MotionDemand>(participant, spec(TopicKind::kMotionDemand));
  }
  if (groups_.has(Group::kAllocator)) {
    as_topic_ = dds::Topic<ev4wd_AllocatorStatus>(participant, spec(TopicKind::kAllocatorStatus));
  }
  if (groups_.has(Group::kPlantStep)) {
    ps_topic_ = dds::Topic<ev4wd_PlantStep>(participant, spec(TopicKind::kPlantStep));
  }
  if (!follow_runs_) {
    subscribe_per_step();
  }
}

void Spy::subscribe_per_step() {
  if (ws_topic_) {
    ws_reader_ = dds::Reader<ev4wd_WheelState>(participant_, ws_topic_);
    ws_monitor_.emplace(ws_reader_);
  }
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (cmd_topics_[w]) {
      cmd_readers_[w] = dds::Reader<ev4wd_WheelCommand>(participant_, cmd_topics_[w]);
    }
  }
  if (vs_topic_) {
    vs_reader_ = dds::Reader<ev4wd_VehicleState>(participant_, vs_topic_);
  }
  if (md_topic_) {
    md_reader_ = dds::Reader<ev4wd_MotionDemand>(participant_, md_topic_);
  }
  if (as_topic_) {
    as_reader_ = dds::Reader<ev4wd_AllocatorStatus>(participant_, as_topic_);
  }
  if (ps_topic_) {
    ps_reader_ = dds::Reader<ev4wd_PlantStep>(participant_, ps_topic_);
  }
  subscribed_ = true;
}

void Spy::unsubscribe_per_step() noexcept {
  ws_monitor_.reset();  // before its reader
  ws_reader_ = dds::Reader<ev4wd_WheelState>();
  for (auto& r : cmd_readers_) {
    r = dds::Reader<ev4wd_WheelCommand>();
  }
  vs_reader_ = dds::Reader<ev4wd_VehicleState>();
  md_reader_ = dds::Reader<ev4wd_MotionDemand>();
  as_reader_ = dds::Reader<ev4wd_AllocatorStatus>();
  ps_reader_ = dds::Reader<ev4wd_PlantStep>();
  subscribed_ = false;
}

void Spy::poll(int64_t now_ns) noexcept {
  bool want_subscribed = subscribed_;
  drain(status_reader_, take_errors_, [&](const ev4wd_ServiceStatus& s, const dds_sample_info_t& info) {
    // Keyed by (role, index); the map's strings allocate, but only for a new instance (a handful per run).
    try {
      ServiceSeen& seen = services_[role_name(s.role) + "/" + std::to_string(s.index)];
      seen.last = s;
      seen.publication = info.publication_handle;
      ++seen.updates;
      ++status_counts_.samples;
      ++status_total_.samples;
    } catch (const std::exception&) {
      ++take_errors_;
    }
  });
  drain(run_reader_, take_errors_, [&](const ev4wd_RunControl& r, const dds_sample_info_t&) {
    if (!std::isfinite(r.dt_s)) {
      ++run_counts_.invalid;
      ++run_total_.invalid;
      return;
    }
    ++run_counts_.samples;
    ++run_total_.samples;
    run_last_ = r;
    if (r.command == ev4wd_RUN_START) {
      want_subscribed = true;
    } else if (r.command == ev4wd_RUN_STOP) {
      want_subscribed = false;
    }
    if (run_seen_.size() < kRunSeenMax) {
      run_seen_.push_back(r);
    }
  });
  drain(ws_reader_, take_errors_, [&](const ev4wd_WheelState& s, const dds_sample_info_t&) {
    if (s.wheel >= kWheels) {
      ++ws_invalid_unknown_;
      return;
    }
    if (!svc::valid(s)) {
      ws_streams_[s.wheel].invalid(now_ns);
      return;
    }
    ws_streams_[s.wheel].valid(s.step, now_ns);
    ws_last_[s.wheel] = s;
  });
  for (std::size_t w = 0; w < kWheels; ++w) {
    drain(cmd_readers_[w], take_errors_, [&](const ev4wd_WheelCommand& c, const dds_sample_info_t&) {
      if (!svc::valid(c) || c.wheel != w) {
        cmd_streams_[w].invalid(now_ns);
        return;
      }
      cmd_streams_[w].valid(c.step, now_ns);
      cmd_last_[w] = c;
    });
  }
  drain(vs_reader_, take_errors_, [&](const ev4wd_VehicleState& s, const dds_sample_info_t&) {
    if (!svc::valid(s)) {
      vs_stream_.invalid(now_ns);
      return;
    }
    vs_stream_.valid(s.step, now_ns);
    vs_last_ = s;
  });
  drain(md_reader_, take_errors_, [&](const ev4wd_MotionDemand& s, const dds_sample_info_t&) {
    if (!svc::valid(s)) {
      md_stream_.invalid(now_ns);
      return;
    }
    md_stream_.valid(s.step, now_ns);
    md_last_ = s;
  });
  drain(as_reader_, take_errors_, [&](const ev4wd_AllocatorStatus& s, const dds_sample_info_t&) {
    if (!svc::valid(s)) {
      as_stream_.invalid(now_ns);
      return;
    }
    as_stream_.valid(s.step, now_ns);
    as_last_ = s;
    as_status_seen_ |= s.status;
    as_solve_max_us_ = std::max(as_solve_max_us_, s.solve_time_us);
  });
  drain(ps_reader_, take_errors_, [&](const ev4wd_PlantStep& s, const dds_sample_info_t&) {
    if (!svc::valid(s)) {
      ps_stream_.invalid(now_ns);
      return;
    }
    ps_stream_.valid(s.step, now_ns);
  });
  if (!follow_runs_) {
    return;
  }
  // Following runs: per-step readers from RUN_START to RUN_STOP (or until the launcher is gone without one), so
  // that they never exist while the services count matched readers at their start barrier.
  if (want_subscribed && subscribed_ && run_reader_.matched_writers() == 0) {
    want_subscribed = false;
  }
  if (want_subscribed && !subscribed_) {
    try {
      subscribe_per_step();
      ++subscriptions_;
    } catch (const std::exception&) {
      ++subscribe_errors_;
      unsubscribe_per_step();
    }
  } else if (!want_subscribed && subscribed_) {
    unsubscribe_per_step();
  }
}

nlohmann::json Spy::services_json() {
  std::array<dds::WriterInfo, dds::WriterMonitor::kMaxWriters> writers{};
  const std::size_t n = status_monitor_ ? status_monitor_->snapshot(writers) : 0;
  nlohmann::json out = nlohmann::json::object();
  for (auto& [key, seen] : services_) {
    const ev4wd_ServiceStatus& s = seen.last;
    nlohmann::json j = {{"role", role_name(s.role)},    {"index", s.index},
                        {"state", state_name(s.state)}, {"last_step_done", s.last_step_done},
                        {"fault_code", s.fault_code},   {"run_id", s.run_id},
                        {"updates", seen.updates}};
    if (s.role == ev4wd_ROLE_WHEEL && s.index < kWheels) {
      j["wheel"] = std::string(kWheelNames[s.index]);
    }
    // The writer of the last sample: its identity (USER_DATA, the process's name) and whether it is alive
    // (its ServiceStatus writer's 100 ms liveliness lease).
    bool alive = false;
    std::string writer = "unknown";
    std::string process;
    for (std::size_t i = 0; i < n; ++i) {
      if (writers[i].publication_handle == seen.publication) {
        alive = writers[i].alive;
        writer = liveliness_name(writers[i]);
        process = std::string(writers[i].identity_view());
      }
    }
    j["writer_alive"] = alive;
    j["writer"] = writer;
    j["process"] = process;
    out[key] = j;
    seen.updates = 0;
  }
  return out;
}

nlohmann::json Spy::wheels_json(int64_t now_ns) {
  nlohmann::json out = nlohmann::json::object();
  std::array<dds::WriterInfo, dds::WriterMonitor::kMaxWriters> writers{};
  const std::size_t n = ws_monitor_ ? ws_monitor_->snapshot(writers) : 0;
  const WheelLiveness live = wheel_liveness(std::span<const dds::WriterInfo>(writers.data(), n));
  ever_alive_ |= live.alive;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::uint32_t bit = 1U << w;
    nlohmann::json j;
    if (groups_.has(Group::kWheelState)) {
      j["alive"] = (live.alive & bit) != 0;
      // Not alive although it was: "lost" while its writer is still matched (killed, or hung), "gone" once it
      // left (deleted its writer, or the participant lease expired); "none": never seen.
      j["lost"] = (live.alive & bit) == 0 && (ever_alive_ & bit) != 0;
      j["liveliness"] = (live.alive & bit) != 0                               ? "alive"
                        : (live.lost & bit) != 0                              ? "lost"
                        : (live.known & bit) != 0 || (ever_alive_ & bit) != 0 ? "gone"
                                                                              : "none";
      StepStream& st = ws_streams_[w];
      const StreamCounts c = st.take_interval();
      j["samples"] = c.samples;
      j["gaps"] = c.gaps;
      j["steps_lost"] = c.lost;
      j["invalid"] = c.invalid;
      if (const auto& s = ws_last_[w]) {
        j["step"] = s->step;
        j["age_ms"] = age_ms(now_ns, st.last_rx_ns());
        j["torque_nm"] = s->torque_nm;
        j["omega_m_rad_s"] = s->omega_m_rad_s;
        j["i_d_a"] = s->i_d_a;
        j["i_q_a"] = s->i_q_a;
        j["i_dt_a"] = s->i_dt_a;
        j["i_qt_a"] = s->i_qt_a;
        j["p_in_w"] = s->p_in_w;
        j["torque_max_nm"] = s->torque_max_nm;
        j["torque_min_nm"] = s->torque_min_nm;
        j["health"] = s->health;
        j["health_names"] = wheel_health_names(s->health);
        j["rejected_commands"] = s->rejected_commands;
        j["rejected_samples"] = s->rejected_samples;
        j["loop_latency_us"] = s->loop_latency_us;
        j["deadline_misses"] = s->deadline_misses;
        // Loss powers, voltages and the step's energies (the recorder's ledger), every field of WheelState.
        j["p_copper_w"] = s->p_copper_w;
        j["p_iron_w"] = s->p_iron_w;
        j["p_series_w"] = s->p_series_w;
        j["u_d_v"] = s->u_d_v;
        j["u_q_v"] = s->u_q_v;
        j["e_in_j"] = s->e_in_j;
        j["e_copper_j"] = s->e_copper_j;
        j["e_series_j"] = s->e_series_j;
        j["e_iron_j"] = s->e_iron_j;
        j["e_mech_j"] = s->e_mech_j;
        j["e_magnetic_change_j"] = s->e_magnetic_change_j;
      }
    }
    if (groups_.has(Group::kWheelCommand)) {
      nlohmann::json c;
      const StreamCounts cc = cmd_streams_[w].take_interval();
      c["samples"] = cc.samples;
      c["gaps"] = cc.gaps;
      c["steps_lost"] = cc.lost;
      c["invalid"] = cc.invalid;
      c["writers"] = writers_of(cmd_readers_[w]);
      if (const auto& s = cmd_last_[w]) {
        c["step"] = s->step;
        c["age_ms"] = age_ms(now_ns, cmd_streams_[w].last_rx_ns());
        c["mode"] = mode_name(s->mode);
        c["torque_nm"] = s->torque_nm;
        c["u_d_v"] = s->u_d_v;
        c["u_q_v"] = s->u_q_v;
      }
      j["command"] = c;
    }
    out[std::string(kWheelNames[w])] = j;
  }
  return out;
}

nlohmann::json Spy::topic_json(const StreamCounts& interval, const StreamCounts& total, dds_return_t writers,
                               double interval_s) {
  return {{"writers", writers},
          {"samples", interval.samples},
          {"rate_hz", interval_s > 0.0 ? static_cast<double>(interval.samples) / interval_s : 0.0},
          {"gaps", interval.gaps},
          {"steps_lost", interval.lost},
          {"backwards", interval.backwards},
          {"invalid", interval.invalid},
          {"total_samples", total.samples},
          {"total_steps_lost", total.lost},
          {"total_invalid", total.invalid}};
}

void Spy::add_incompatible(nlohmann::json& topic, dds_entity_t reader) {
  dds_requested_incompatible_qos_status_t st{};
  if (reader > 0 && dds_get_requested_incompatible_qos_status(reader, &st) == DDS_RETCODE_OK) {
    topic["incompatible_writers"] = st.total_count;
    topic["incompatible_policy_id"] = st.last_policy_id;
  } else {
    topic["incompatible_writers"] = 0;
  }
}

nlohmann::json Spy::report(int64_t now_ns, double t_s, double interval_s, bool final) {
  ++report_;
  nlohmann::json j;
  j["spy"] = {{"report", report_},
              {"t_s", t_s},
              {"interval_s", interval_s},
              {"final", final},
              {"topics", groups_.names()},
              {"take_errors", take_errors_},
              {"subscribe", follow_runs_ ? "run" : "always"},
              {"subscribed", subscribed_},
              {"subscriptions", subscriptions_},
              {"subscribe_errors", subscribe_errors_}};
  nlohmann::json topics = nlohmann::json::object();

  // Topic totals first (the per-stream interval counters are consumed by the blocks below).
  auto sum = [](const std::array<StepStream, kWheels>& streams, bool total) {
    StreamCounts c{};
    for (const auto& s : streams) {
      c += total ? s.total() : s.interval();
    }
    return c;
  };
  if (groups_.has(Group::kStatus)) {
    topics["ServiceStatus"] = topic_json(status_counts_, status_total_, writers_of(status_reader_), interval_s);
    add_incompatible(topics["ServiceStatus"], status_reader_.handle());
    j["services"] = services_json();
    status_counts_ = StreamCounts{};
  }
  if (groups_.has(Group::kRun)) {
    topics["RunControl"] = topic_json(run_counts_, run_total_, writers_of(run_reader_), interval_s);
    add_incompatible(topics["RunControl"], run_reader_.handle());
    auto run_json = [](const ev4wd_RunControl& r) {
      return nlohmann::json{{"command", command_name(r.command)}, {"clock", clock_name(r.clock)}, {"run_id", r.run_id},
                            {"first_step", r.first_step},         {"last_step", r.last_step},     {"dt_s", r.dt_s}};
    };
    nlohmann::json seen = nlohmann::json::array();
    for (const auto& r : run_seen_) {
      seen.push_back(run_json(r));
    }
    j["run_control"] = {{"seen", seen}, {"last", run_last_ ? run_json(*run_last_) : nlohmann::json()}};
    run_seen_.clear();
    run_counts_ = StreamCounts{};
  }
  if (groups_.has(Group::kWheelState)) {
    StreamCounts i = sum(ws_streams_, false);
    StreamCounts t = sum(ws_streams_, true);
    i.invalid += ws_invalid_unknown_;
    t.invalid += ws_invalid_unknown_;
    ws_invalid_unknown_ = 0;
    topics["WheelState"] = topic_json(i, t, writers_of(ws_reader_), interval_s);
    add_incompatible(topics["WheelState"], ws_reader_.handle());
  }
  if (groups_.has(Group::kWheelCommand)) {
    dds_return_t writers = 0;
    for (const auto& r : cmd_readers_) {
      writers += writers_of(r);
    }
    topics["WheelCommand"] = topic_json(sum(cmd_streams_, false), sum(cmd_streams_, true), writers, interval_s);
    std::uint32_t incompatible = 0;
    for (const auto& r : cmd_readers_) {
      dds_requested_incompatible_qos_status_t st{};
      if (r.valid() && dds_get_requested_incompatible_qos_status(r.handle(), &st) == DDS_RETCODE_OK) {
        incompatible += st.total_count;
      }
    }
    topics["WheelCommand"]["incompatible_writers"] = incompatible;
  }
  if (groups_.has(Group::kWheelState) || groups_.has(Group::kWheelCommand)) {
    j["wheels"] = wheels_json(now_ns);
    if (groups_.has(Group::kWheelState)) {
      std::uint32_t mask = 0;
      for (std::size_t w = 0; w < kWheels; ++w) {
        mask |= j["wheels"][std::string(kWheelNames[w])]["alive"].get<bool>() ? 1U << w : 0U;
      }
      j["wheels_alive_mask"] = mask;
      j["wheels_alive"] = wheel_mask_names(mask);
    }
  }
  if (groups_.has(Group::kAllocator)) {
    topics["AllocatorStatus"] =
        topic_json(as_stream_.interval(), as_stream_.total(), writers_of(as_reader_), interval_s);
    add_incompatible(topics["AllocatorStatus"], as_reader_.handle());
    topics["AllocatorStatus"]["first_step"] =
        as_stream_.seen() ? nlohmann::json(as_stream_.first_step()) : nlohmann::json();
    const bool fresh = as_stream_.take_interval().samples > 0;  // the interval's OR and maximum mean something
    if (as_last_) {
      const ev4wd_AllocatorStatus& s = *as_last_;
      j["allocator"] = {
          {"step", s.step},
          {"age_ms", age_ms(now_ns, as_stream_.last_rx_ns())},
          {"status", s.status},
          {"status_names", alloc_status_names(s.status)},
          {"status_seen", fresh ? nlohmann::json(as_status_seen_) : nlohmann::json()},
          {"status_seen_names", fresh ? nlohmann::json(alloc_status_names(as_status_seen_)) : nlohmann::json()},
          {"wheels_alive_mask", s.wheels_alive_mask},
          {"wheels_alive", wheel_mask_names(s.wheels_alive_mask)},
          {"solve_time_us", s.solve_time_us},
          {"solve_time_us_max", fresh ? nlohmann::json(as_solve_max_us_) : nlohmann::json()},
          {"solved", s.solved},
          {"iterations", s.iterations},
          {"fx_unallocated_n", s.fx_unallocated_n},
          {"mz_unallocated_nm", s.mz_unallocated_nm},
          {"rejected_inputs", s.rejected_inputs},
          {"deadline_misses", s.deadline_misses},
          {"loop_latency_us", s.loop_latency_us},
          {"torque_planned_nm", std::vector<double>(std::begin(s.torque_planned_nm), std::end(s.torque_planned_nm))}};
    } else {
      j["allocator"] = nullptr;
    }
    as_status_seen_ = 0;
    as_solve_max_us_ = 0.0;
  }
  if (groups_.has(Group::kVehicle)) {
    topics["VehicleState"] = topic_json(vs_stream_.interval(), vs_stream_.total(), writers_of(vs_reader_), interval_s);
    add_incompatible(topics["VehicleState"], vs_reader_.handle());
    topics["VehicleState"]["first_step"] =
        vs_stream_.seen() ? nlohmann::json(vs_stream_.first_step()) : nlohmann::json();
    vs_stream_.take_interval();
    if (vs_last_) {
      const ev4wd_VehicleState& s = *vs_last_;
      j["vehicle"] = {{"step", s.step},       {"age_ms", age_ms(now_ns, vs_stream_.last_rx_ns())},
                      {"t_s", s.t_s},         {"vx_m_s", s.vx_m_s},
                      {"vy_m_s", s.vy_m_s},   {"yaw_rate_rad_s", s.yaw_rate_rad_s},
                      {"x_m", s.x_m},         {"y_m", s.y_m},
                      {"yaw_rad", s.yaw_rad}, {"ax_m_s2", s.ax_m_s2},
                      {"ay_m_s2", s.ay_m_s2}, {"steer_rad", s.steer_rad}};
      auto tires = [](const double(&a)[kWheels]) { return std::vector<double>(std::begin(a), std::end(a)); };
      j["vehicle"]["omega_rad_s"] = tires(s.omega_rad_s);  // per tire: fl, fr, rl, rr
      j["vehicle"]["fz_n"] = tires(s.fz_n);
      j["vehicle"]["fx_n"] = tires(s.fx_n);
      j["vehicle"]["fy_n"] = tires(s.fy_n);
      j["vehicle"]["slip_ratio"] = tires(s.slip_ratio);
      j["vehicle"]["slip_angle_rad"] = tires(s.slip_angle_rad);
    } else {
      j["vehicle"] = nullptr;
    }
  }
  if (groups_.has(Group::kDemand)) {
    topics["MotionDemand"] = topic_json(md_stream_.interval(), md_stream_.total(), writers_of(md_reader_), interval_s);
    add_incompatible(topics["MotionDemand"], md_reader_.handle());
    topics["MotionDemand"]["first_step"] =
        md_stream_.seen() ? nlohmann::json(md_stream_.first_step()) : nlohmann::json();
    md_stream_.take_interval();
    if (md_last_) {
      const ev4wd_MotionDemand& s = *md_last_;
      j["demand"] = {{"step", s.step},
                     {"age_ms", age_ms(now_ns, md_stream_.last_rx_ns())},
                     {"fx_total_n", s.fx_total_n},
                     {"mz_nm", s.mz_nm},
                     {"vx_ref_m_s", s.vx_ref_m_s},
                     {"yaw_rate_ref_rad_s", s.yaw_rate_ref_rad_s},
                     {"steer_rad", s.steer_rad},
                     {"finished", s.finished}};
    } else {
      j["demand"] = nullptr;
    }
  }
  if (groups_.has(Group::kPlantStep)) {
    topics["PlantStep"] = topic_json(ps_stream_.interval(), ps_stream_.total(), writers_of(ps_reader_), interval_s);
    add_incompatible(topics["PlantStep"], ps_reader_.handle());
    topics["PlantStep"]["first_step"] = ps_stream_.seen() ? nlohmann::json(ps_stream_.first_step()) : nlohmann::json();
    ps_stream_.take_interval();
  }
  j["topics"] = topics;
  return j;
}

}  // namespace ev4wd::spy

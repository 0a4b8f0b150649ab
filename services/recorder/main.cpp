// ev4wd-recorder: subscribes to every per-step topic, rebuilds the simulator's StepRecords from the samples and
// writes the same trace and summary.json as ev4wd-sim (common/sim: Ledger, make_summary, TraceWriter).
//
// No sample lost: reliable readers with KEEP_ALL history; the writers keep a deep history (shell.hpp). Every
// stream (topic x wheel) is checked for step gaps; a summary built on missing samples says so in its "recorder"
// block and in a top-level "warning", and the recorder exits non-zero.
//
// Step k's record takes VehicleState(k), MotionDemand(k), AllocatorStatus(k), PlantStep(k) and the four
// WheelState(k + 1) (which carry what the wheels did over step k); a wheel that was lost (its writer's liveliness
// expired) is not waited for after its last sample: those steps are recorded without it and counted. Records are added
// to the ledger in step order, the per-wheel energies summed in wheel order, as Simulation::step does.
#include <array>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>

#include "params/presets.hpp"
#include "shell/shell.hpp"
#include "sim/summary.hpp"
#include "sim/trace.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

enum Stream : std::size_t { kVs = 0, kMd, kAs, kPs, kWs0, kStreams = kWs0 + kWheels };
constexpr std::uint32_t kComplete = (1U << kStreams) - 1U;

struct Slot {
  std::uint64_t k = ~0ULL;
  std::uint32_t have = 0;
  StepRecord r;
  PerWheel<std::array<double, 6>> e{};  // e_in, e_copper, e_series, e_iron, e_mech, e_magnetic_change
};

dds::QosSpec keep_all(dds::TopicKind kind, dds::Clock clock) {
  dds::QosSpec s = dds::qos_spec(kind, clock);
  s.history_depth = 0;  // KEEP_ALL
  s.deadline_ns = DDS_INFINITY;
  s.liveliness_lease_ns = DDS_INFINITY;  // request <= offer: matches every writer's lease
  return s;
}

class Recorder {
 public:
  static constexpr std::size_t kRing = 16384;

  Recorder(const ServiceOptions& o, ServiceShell& shell, std::string out_dir, bool trace, int trace_every)
      : o_(o),
        cfg_(make_sim_config(o)),
        steps_(steps_total(cfg_)),
        out_dir_(std::move(out_dir)),
        ledger_(static_cast<std::size_t>(steps_) + 1),
        slots_(kRing),
        vs_topic_(shell.participant(), shell.clock()),
        md_topic_(shell.participant(), shell.clock()),
        ws_topic_(shell.participant(), shell.clock()),
        as_topic_(shell.participant(), shell.clock()),
        ps_topic_(shell.participant(), shell.clock()),
        vs_reader_(shell.participant(), vs_topic_, keep_all(dds::TopicKind::kVehicleState, shell.clock())),
        md_reader_(shell.participant(), md_topic_, keep_all(dds::TopicKind::kMotionDemand, shell.clock())),
        ws_reader_(shell.participant(), ws_topic_, keep_all(dds::TopicKind::kWheelState, shell.clock())),
        as_reader_(shell.participant(), as_topic_, keep_all(dds::TopicKind::kAllocatorStatus, shell.clock())),
        ps_reader_(shell.participant(), ps_topic_, keep_all(dds::TopicKind::kPlantStep, shell.clock())),
        listener_(&Recorder::on_data, this),
        monitor_(ws_reader_, &Recorder::on_data, this),
        liveliness_(monitor_) {
    std::filesystem::create_directories(out_dir_);
    if (trace) {
      trace_ = std::make_unique<TraceWriter>(out_dir_ + "/trace.csv", "", trace_every);
    }
  }

  [[nodiscard]] bool matched() const {
    return vs_reader_.matched_writers() >= 1 && md_reader_.matched_writers() >= 1 &&
           ws_reader_.matched_writers() >= o_.wheel_writers && as_reader_.matched_writers() >= 1 &&
           ps_reader_.matched_writers() >= 1;
  }
  [[nodiscard]] std::uint64_t step() const {
    std::lock_guard lock(mutex_);
    return next_;
  }
  [[nodiscard]] bool done() const { return step() >= steps_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }

  void start() {
    {
      std::lock_guard lock(mutex_);
      t0_ = std::chrono::steady_clock::now();
      started_ = true;
    }
    for (const dds::Entity* r : readers()) {
      listener_.attach(*r);  // WheelState: woken by the WriterMonitor's listener
    }
    on_data(0, this);
  }

  void stop_listening() {
    std::lock_guard lock(mutex_);
    started_ = false;
    for (const dds::Entity* r : readers()) {
      dds::DataListener::detach(*r);
    }
  }

  /// Takes what arrived and emits the steps it completes; called periodically too, so that steps waiting only for
  /// a wheel that was lost meanwhile are emitted even when nothing else arrives.
  void poll() {
    std::lock_guard lock(mutex_);
    const std::uint32_t live = liveliness_.mask();
    if (live != last_live_) {
      spdlog::info("wheels with an alive WheelState writer: {} (was {})", wheel_list(live), wheel_list(last_live_));
      last_live_ = live;
    }
    if (started_) {
      drain();
    }
  }

  /// Writes summary.json (and closes the trace). Returns true if the record is complete.
  bool finish() {
    std::lock_guard lock(mutex_);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    // Anything still pending is incomplete: flush it in order so the summary covers what arrived.
    while (next_ < steps_ && next_ < max_seen_ + 1) {
      emit_next(/*forced=*/true);
    }
    if (trace_) {
      trace_->close();
    }
    const std::uint64_t missing_steps = steps_ - ledger_.steps() + incomplete_;
    const bool complete = lost_ == 0 && incomplete_ == 0 && ledger_.steps() == steps_;
    SummaryMeta meta;
    meta.scenario = cfg_.maneuver.name;
    meta.strategy = o_.strategy;
    meta.vehicle = cfg_.vehicle_source;
    meta.vehicle_fingerprint = params_fingerprint(cfg_.vehicle);
    meta.ts_s = cfg_.ts_s;
    meta.wall_s = wall;
    meta.mode = lockstep(o_) ? "distributed-lockstep" : "distributed-realtime";
    nlohmann::json j = make_summary(meta, ledger_);
    j["recorder"] = {{"complete", complete},
                     {"steps_expected", steps_},
                     {"steps_recorded", ledger_.steps()},
                     {"steps_incomplete", incomplete_},
                     {"samples_received", received_},
                     {"samples_lost", lost_},
                     {"samples_out_of_order", out_of_order_},
                     {"samples_rejected", rejected_},
                     {"wheel_steps_lost", wheel_steps_lost_json()}};
    if (!complete) {
      j["warning"] = fmt::format(
          "INCOMPLETE RECORD: {} samples lost, {} steps incomplete or missing; the numbers "
          "above are built on missing samples",
          lost_, missing_steps);
      spdlog::error("{}", j["warning"].get<std::string>());
    }
    write_json_file(out_dir_ + "/summary.json", j);
    spdlog::info("wrote {}/summary.json: {} steps, energy {:.6f} kJ, {} samples received, {} lost", out_dir_,
                 ledger_.steps(), j["energy_kj"].get<double>(), received_, lost_);
    return complete;
  }

 private:
  std::array<const dds::Entity*, 4> readers() const { return {&vs_reader_, &md_reader_, &as_reader_, &ps_reader_}; }

  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<Recorder*>(arg);
    std::lock_guard lock(self->mutex_);
    if (self->started_) {
      self->drain();
    }
  }

  // caller holds mutex_. The parts step k needs: every stream, except the WheelState of a wheel that is lost (its
  // writer's liveliness expired) and sent nothing for step k + 1 (it never will: its samples were reliable and its
  // lease is over). Those steps are complete for the wheels that were there; counted in wheel_steps_lost.
  [[nodiscard]] std::uint32_t required(std::uint64_t k) const {
    const std::uint32_t live = liveliness_.mask();
    std::uint32_t need = kComplete;
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (((live >> w) & 1U) == 0 && k >= expected_[kWs0 + w]) {
        need &= ~(1U << (kWs0 + w));
      }
    }
    return need;
  }

  // caller holds mutex_. Per wheel that was lost: how many steps were recorded without it, and the first one.
  [[nodiscard]] nlohmann::json wheel_steps_lost_json() const {
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (wheel_steps_lost_[w] > 0) {
        j[std::string(kWheelNames[w])] = {{"steps", wheel_steps_lost_[w]}, {"first_step", first_step_lost_[w]}};
      }
    }
    return j;
  }

  // caller holds mutex_. Returns the slot for step k (nullptr if k is already emitted).
  Slot* slot_for(std::size_t stream, std::uint64_t k) {
    // gap detection per stream
    if (k > expected_[stream]) {
      lost_ += k - expected_[stream];
      log_.warn("stream {}: steps {}..{} never arrived", stream, expected_[stream], k - 1);
    } else if (k < expected_[stream]) {
      ++out_of_order_;
    }
    expected_[stream] = std::max(expected_[stream], k + 1);
    if (k < next_ || k >= steps_) {
      return nullptr;
    }
    while (k >= next_ + kRing) {
      emit_next(/*forced=*/true);  // overflow policy: the oldest pending step is recorded incomplete
    }
    max_seen_ = std::max(max_seen_, k);
    Slot& s = slots_[k % kRing];
    if (s.k != k) {
      s = Slot{};
      s.k = k;
      s.r.step = k;
      s.r.t_s = static_cast<double>(k) * cfg_.ts_s;
      s.r.mu = cfg_.maneuver.mu;
    }
    return &s;
  }

  void drain() {
    ev4wd_VehicleState v{};
    while (vs_reader_.take_one(v) == 1) {
      ++received_;
      if (!valid(v)) {
        ++rejected_;
        continue;
      }
      if (Slot* s = slot_for(kVs, v.step)) {
        StepRecord& r = s->r;
        r.x_m = v.x_m;
        r.y_m = v.y_m;
        r.yaw_rad = v.yaw_rad;
        r.vx_m_s = v.vx_m_s;
        r.vy_m_s = v.vy_m_s;
        r.yaw_rate_rad_s = v.yaw_rate_rad_s;
        for (std::size_t w = 0; w < kWheels; ++w) {
          r.omega_rad_s[w] = v.omega_rad_s[w];
        }
        s->have |= 1U << kVs;
      }
    }
    ev4wd_MotionDemand d{};
    while (md_reader_.take_one(d) == 1) {
      ++received_;
      if (!valid(d)) {
        ++rejected_;
        continue;
      }
      if (Slot* s = slot_for(kMd, d.step)) {
        s->r.vx_ref_m_s = d.vx_ref_m_s;
        s->r.yaw_rate_ref_rad_s = d.yaw_rate_ref_rad_s;
        s->r.steer_rad = d.steer_rad;
        s->r.fx_demand_n = d.fx_total_n;
        s->r.mz_demand_nm = d.mz_nm;
        s->have |= 1U << kMd;
      }
    }
    ev4wd_AllocatorStatus a{};
    while (as_reader_.take_one(a) == 1) {
      ++received_;
      if (!valid(a)) {
        ++rejected_;
        continue;
      }
      if (Slot* s = slot_for(kAs, a.step)) {
        s->r.fx_unallocated_n = a.fx_unallocated_n;
        s->r.mz_unallocated_nm = a.mz_unallocated_nm;
        s->r.alloc_status = a.status;
        s->r.wheels_allocated = a.wheels_alive_mask;
        s->r.solve_time_us = a.solve_time_us;
        s->r.iterations = static_cast<int>(a.iterations);
        s->r.solved = a.solved || a.solve_time_us > 0.0;  // as Simulation::step
        for (std::size_t w = 0; w < kWheels; ++w) {
          s->r.torque_planned_nm[w] = a.torque_planned_nm[w];
        }
        s->have |= 1U << kAs;
      }
    }
    ev4wd_PlantStep p{};
    while (ps_reader_.take_one(p) == 1) {
      ++received_;
      if (!valid(p)) {
        ++rejected_;
        continue;
      }
      if (!kinetic_start_set_) {
        ledger_.set_kinetic_start(p.kinetic_start_j);
        kinetic_start_set_ = true;
      }
      if (Slot* s = slot_for(kPs, p.step)) {
        StepRecord& r = s->r;
        for (std::size_t w = 0; w < kWheels; ++w) {
          r.fz_n[w] = p.fz_n[w];
          r.fx_n[w] = p.fx_n[w];
          r.fy_n[w] = p.fy_n[w];
          r.kappa[w] = p.slip_ratio[w];
          r.alpha_rad[w] = p.slip_angle_rad[w];
        }
        r.e_drive_j = p.e_drive_j;
        r.e_slip_long_j = p.e_slip_long_j;
        r.e_slip_lat_j = p.e_slip_lat_j;
        r.e_drag_j = p.e_drag_j;
        r.e_rolling_j = p.e_rolling_j;
        r.kinetic_after_j = p.kinetic_after_j;
        s->have |= 1U << kPs;
      }
    }
    ev4wd_WheelState ws{};
    while (ws_reader_.take_one(ws) == 1) {
      ++received_;
      if (!valid(ws)) {
        ++rejected_;
        continue;
      }
      if (ws.step == 0) {
        continue;  // the initial state: no step behind it
      }
      const std::size_t w = ws.wheel;
      if (Slot* s = slot_for(kWs0 + w, ws.step - 1)) {
        StepRecord& r = s->r;
        r.torque_nm[w] = ws.torque_nm;
        r.i_d_a[w] = ws.i_d_a;
        r.i_q_a[w] = ws.i_q_a;
        r.u_d_v[w] = ws.u_d_v;
        r.u_q_v[w] = ws.u_q_v;
        r.p_in_w[w] = ws.e_in_j / cfg_.ts_s;
        r.wheel_health[w] = ws.health;
        s->e[w] = {ws.e_in_j, ws.e_copper_j, ws.e_series_j, ws.e_iron_j, ws.e_mech_j, ws.e_magnetic_change_j};
        s->have |= 1U << (kWs0 + w);
      }
    }
    while (next_ < steps_ && slots_[next_ % kRing].k == next_ &&
           (slots_[next_ % kRing].have & required(next_)) == required(next_)) {
      emit_next(false);
    }
  }

  // caller holds mutex_
  void emit_next(bool forced) {
    Slot& s = slots_[next_ % kRing];
    if (s.k != next_) {
      ++incomplete_;  // nothing at all arrived for this step
      ++next_;
      return;
    }
    const std::uint32_t need = required(next_);
    if ((s.have & need) != need) {
      ++incomplete_;
      log_.warn("step {} recorded incomplete (parts 0x{:x})", next_, s.have);
      static_cast<void>(forced);
    }
    for (std::size_t w = 0; w < kWheels; ++w) {
      if ((s.have & (1U << (kWs0 + w))) == 0 && (need & (1U << (kWs0 + w))) == 0) {
        if (wheel_steps_lost_[w]++ == 0) {
          first_step_lost_[w] = next_;
          spdlog::warn("wheel {} lost: steps from {} on are recorded without it", kWheelNames[w], next_);
        }
      }
    }
    StepRecord& r = s.r;
    for (std::size_t w = 0; w < kWheels; ++w) {  // wheel order, as Simulation::step sums them
      r.e_in_j += s.e[w][0];
      r.e_copper_j += s.e[w][1];
      r.e_series_j += s.e[w][2];
      r.e_iron_j += s.e[w][3];
      r.e_motor_mech_j += s.e[w][4];
      r.e_magnetic_change_j += s.e[w][5];
    }
    ledger_.add(r);
    if (trace_) {
      trace_->add(r);
    }
    s.k = ~0ULL;
    ++next_;
  }

  const ServiceOptions& o_;
  SimConfig cfg_;
  std::uint64_t steps_;
  std::string out_dir_;
  Ledger ledger_;
  std::unique_ptr<TraceWriter> trace_;
  std::vector<Slot> slots_;
  dds::Topic<ev4wd_VehicleState> vs_topic_;
  dds::Topic<ev4wd_MotionDemand> md_topic_;
  dds::Topic<ev4wd_WheelState> ws_topic_;
  dds::Topic<ev4wd_AllocatorStatus> as_topic_;
  dds::Topic<ev4wd_PlantStep> ps_topic_;
  dds::Reader<ev4wd_VehicleState> vs_reader_;
  dds::Reader<ev4wd_MotionDemand> md_reader_;
  dds::Reader<ev4wd_WheelState> ws_reader_;
  dds::Reader<ev4wd_AllocatorStatus> as_reader_;
  dds::Reader<ev4wd_PlantStep> ps_reader_;
  dds::DataListener listener_;
  dds::WriterMonitor monitor_;
  WheelLiveliness liveliness_;
  std::uint32_t last_live_ = 0;
  mutable std::mutex mutex_;
  bool started_ = false;
  PerWheel<std::uint64_t> wheel_steps_lost_{};
  PerWheel<std::uint64_t> first_step_lost_{};
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::array<std::uint64_t, kStreams> expected_{};
  std::uint64_t next_ = 0;
  std::uint64_t max_seen_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t out_of_order_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t incomplete_ = 0;
  bool kinetic_start_set_ = false;
  RateLimitedLog log_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-recorder: records every per-step topic and writes ev4wd-sim's trace and summary.json"};
  ServiceOptions o;
  std::string out_dir = "out";
  bool no_trace = false;
  int trace_every = 10;
  add_common_options(app, o);
  app.add_option("--out", out_dir, "output folder (trace.csv, summary.json)")->capture_default_str();
  app.add_option("--trace-every", trace_every, "keep one step in N in the trace")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--no-trace", no_trace, "write no trace, only summary.json");
  CLI11_PARSE(app, argc, argv);
  return serve("recorder", o, [&] {
    ServiceShell shell("recorder", ev4wd_ROLE_TOOL, {0}, o);
    Recorder rec(o, shell, out_dir, !no_trace, trace_every);
    spdlog::info("scenario {}, {} steps, mode {}, domain {}, out {}", o.scenario, rec.steps(), o.mode, o.domain_id,
                 out_dir);
    ev4wd_RunControl start{};
    if (!shell.wait_for_start([&] { return rec.matched(); }, start)) {
      return dds::ShutdownSignal::requested() ? 0 : 1;
    }
    shell.publish(ev4wd_SERVICE_RUNNING, 0);
    rec.start();
    {
      Heartbeat beat(shell, [&] { return rec.step(); }, [] { return 0U; });
      shell.wait_until([&] {
        rec.poll();
        return rec.done();
      });
    }
    rec.stop_listening();
    const bool complete = rec.finish();
    // Real time has latest-sample semantics: a step that a service skipped is reported (loudly, in the summary)
    // but is not a recorder failure. In lockstep every step must be complete.
    const bool ok = complete || !lockstep(o);
    shell.publish(ok ? ev4wd_SERVICE_DONE : ev4wd_SERVICE_FAULT, rec.step(), ok ? 0U : 2U);
    shell.stay_until_released();
    return ok ? 0 : 3;
  });
}

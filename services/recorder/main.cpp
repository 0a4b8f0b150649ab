// ev4wd-recorder: subscribes to every per-step topic, rebuilds the simulator's StepRecords from the samples and
// writes the same trace and summary.json as ev4wd-sim (common/sim: Ledger, make_summary, TraceWriter).
//
// No sample lost: reliable readers with KEEP_ALL history; the writers keep a deep history (shell.hpp). The step
// assembly (which parts step k needs, gaps, a lost or rejoining wheel, late samples, complete steps, the energy
// balance) is RecordAssembler's (common/sim/record_assembler.hpp); this file converts DDS samples for it, with the
// mask of wheels whose WheelState writer is alive and each WheelState's writer, and writes what it assembled. A
// summary built on missing samples says so in its "recorder" block and in a top-level "warning"; in lockstep the
// recorder then exits non-zero.
#include <array>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>

#include "params/presets.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "sim/record_assembler.hpp"
#include "sim/summary.hpp"
#include "sim/trace.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

dds::QosSpec keep_all(dds::TopicKind kind, dds::Clock clock) {
  dds::QosSpec s = dds::qos_spec(kind, clock);
  s.history_depth = 0;  // KEEP_ALL
  s.deadline_ns = DDS_INFINITY;
  s.liveliness_lease_ns = DDS_INFINITY;  // request <= offer: matches every writer's lease
  return s;
}

/// Real time: the energy balance tolerance for `complete`. Latest-sample semantics: the plant applies the torque
/// of the last WheelState it has at its tick, so a late state makes the plant's step and the wheel's step disagree
/// (each wheel's energies are exact, the pairing is not), and a killed wheel's last torque acts until the plant
/// calls it silent (20 periods). Measured on 4 s of accel-lanechange-decel: 7e-4 with half the deadlines missed on
/// a loaded machine; ten wheel kill/restart cycles in 17 s: 1.5e-3 to 3.7e-3. A wheel recorded as absent while it
/// drove (the fault this guards against) was off by 4e-2 to 2e-1. Lockstep keeps ev4wd-sim's 1e-4.
constexpr double kRealtimeBalanceTolerance = 1e-2;

RecordAssemblerConfig assembler_config(const SimConfig& cfg, bool realtime) {
  RecordAssemblerConfig c;
  c.steps = steps_total(cfg);
  c.ts_s = cfg.ts_s;
  c.mu = cfg.maneuver.mu;
  if (realtime) {
    c.balance_tolerance = kRealtimeBalanceTolerance;
  }
  return c;
}

class Recorder {
 public:
  Recorder(const ServiceOptions& o, ServiceShell& shell, std::string out_dir, bool trace, int trace_every)
      : o_(o),
        cfg_(make_sim_config(o)),
        out_dir_(std::move(out_dir)),
        assembler_(assembler_config(cfg_, !lockstep(o)),
                   [this](const StepRecord& r, bool complete) { on_record(r, complete); }),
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
        ws_writers_(ws_reader_),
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
    return assembler_.next_step();
  }
  [[nodiscard]] bool done() const {
    std::lock_guard lock(mutex_);
    return assembler_.done();
  }
  [[nodiscard]] std::uint64_t steps() const { return steps_total(cfg_); }
  /// Real time: this process's own stalls (read after stop_listening()).
  [[nodiscard]] const rt::OwnStallTracker& own_stalls() const { return stall_; }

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
    if (started_) {
      drain();
    }
  }

  /// Writes summary.json (and closes the trace). Returns true if the record is complete.
  bool finish() {
    std::lock_guard lock(mutex_);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    assembler_.finish();  // what is still pending, complete or not, so that the summary covers what arrived
    if (trace_) {
      trace_->close();
    }
    SummaryMeta meta;
    meta.scenario = cfg_.maneuver.name;
    meta.strategy = o_.strategy;
    meta.vehicle = cfg_.vehicle_source;
    meta.vehicle_fingerprint = params_fingerprint(cfg_.vehicle);
    meta.ts_s = cfg_.ts_s;
    meta.wall_s = wall;
    meta.mode = lockstep(o_) ? "distributed-lockstep" : "distributed-realtime";
    const nlohmann::json j = assembler_.summary(meta);
    if (j.contains("warning")) {
      spdlog::error("{}", j["warning"].get<std::string>());
    }
    for (std::size_t w = 0; w < kWheels; ++w) {
      for (const auto& [first, last] : assembler_.wheel_absence(w)) {
        spdlog::warn("wheel {}: steps {}..{} recorded without it (its writer was lost)", kWheelNames[w], first, last);
      }
    }
    write_json_file(out_dir_ + "/summary.json", j);
    spdlog::info(
        "wrote {}/summary.json: {} steps ({} complete), energy {:.6f} kJ, {} samples received, {} lost, {} late",
        out_dir_, assembler_.steps_recorded(), assembler_.steps_complete(), j["energy_kj"].get<double>(),
        assembler_.samples_received(), assembler_.samples_lost(), assembler_.samples_late());
    return assembler_.complete();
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

  // caller holds mutex_ (called from inside the assembler). Only complete records go into the trace: a row with a
  // missing part would show zeros for it (its step is absent from the trace; t_s says which).
  void on_record(const StepRecord& r, bool complete) {
    if (!complete) {
      log_.warn("step {} recorded incomplete (counted; in no figure and not in the trace)", r.step);
    }
    if (trace_ && complete) {
      trace_->add(r);
    }
  }

  // caller holds mutex_. Real time: a stall of this process (rt::OwnStallTracker: no drain for 10 slices, 50 ms;
  // a live system sends samples every period and poll() drains every 5 ms) expired the leases it watches in its own
  // view: the wheels alive before it stay alive for the assembler while it recovers, so that their steps wait for
  // the samples still queued instead of being recorded without them.
  void drain() {
    const std::uint32_t seen_live = liveliness_.mask();  // read before the clock: a stop between is this drain's gap
    std::uint32_t live = seen_live;
    if (!lockstep(o_)) {
      const int64_t now = now_ns();
      if (stall_.tick(assembler_.next_step(), now, now)) {
        stall_log_.log(stall_.last(), " (the steps it was recording); the wheels' liveliness inside it is its own");
      }
      live = stall_.mask_own_lapses(seen_live, now);
    }
    if (live != last_live_) {
      spdlog::info("wheels with an alive WheelState writer: {} (was {})", wheel_list(live), wheel_list(last_live_));
      last_live_ = live;
    }
    assembler_.set_live_mask(live);
    ev4wd_VehicleState v{};
    while (vs_reader_.take_one(v) == 1) {
      if (!valid(v)) {
        assembler_.reject();
        continue;
      }
      assembler_.add(to_sample(v));
    }
    ev4wd_MotionDemand d{};
    while (md_reader_.take_one(d) == 1) {
      if (!valid(d)) {
        assembler_.reject();
        continue;
      }
      assembler_.add(to_sample(d));
    }
    ev4wd_AllocatorStatus a{};
    while (as_reader_.take_one(a) == 1) {
      if (!valid(a)) {
        assembler_.reject();
        continue;
      }
      assembler_.add(to_sample(a));
    }
    ev4wd_PlantStep p{};
    while (ps_reader_.take_one(p) == 1) {
      if (!valid(p)) {
        assembler_.reject();
        continue;
      }
      assembler_.add(to_sample(p));
    }
    ev4wd_WheelState ws{};
    dds_sample_info_t info{};
    while (ws_reader_.take_one(ws, &info) == 1) {
      if (!valid(ws) || !ws_writers_.speaks_for(info.publication_handle, ws.wheel)) {
        assembler_.reject();
        continue;
      }
      assembler_.add(to_sample(ws, info.publication_handle));  // a restarted wheel process has a new writer
    }
    assembler_.emit_ready();
  }

  const ServiceOptions& o_;
  SimConfig cfg_;
  std::string out_dir_;
  std::unique_ptr<TraceWriter> trace_;
  RecordAssembler assembler_;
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
  dds::WheelWriters ws_writers_;  ///< a wheel's state counts only from a writer in that wheel's partition
  dds::DataListener listener_;
  dds::WriterMonitor monitor_;
  WheelLiveliness liveliness_;
  static constexpr int64_t kStallPeriodNs = 5'000'000;  ///< poll()'s slice: the recorder's "period"
  rt::OwnStallTracker stall_{own_stall_config(kStallPeriodNs)};
  OwnStallLog stall_log_;
  std::uint32_t last_live_ = 0;
  mutable std::mutex mutex_;
  bool started_ = false;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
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
    RealtimeReport report;
    report.start(RealtimeGrant{});  // off the control loop: the recorder asks for no real-time class
    rec.start();
    {
      Heartbeat beat(
          shell, [&] { return rec.step(); }, [] { return 0U; });
      shell.wait_until([&] {
        rec.poll();
        return rec.done();
      });
    }
    rec.stop_listening();
    report.stop();
    if (!lockstep(o)) {
      report.set_own_stalls(&rec.own_stalls());
      report.write(o.rt_report_file, "recorder");
    }
    const bool complete = rec.finish();
    // Real time has latest-sample semantics: a step that a service skipped is reported (loudly, in the summary)
    // but is not a recorder failure. In lockstep every step must be complete.
    const bool ok = complete || !lockstep(o);
    shell.publish(ok ? ev4wd_SERVICE_DONE : ev4wd_SERVICE_FAULT, rec.step(), ok ? 0U : 2U);
    shell.stay_until_released();
    return ok ? 0 : 3;
  });
}

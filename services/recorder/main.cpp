// ev4wd-recorder: subscribes to every per-step topic, rebuilds the simulator's StepRecords from the samples and
// writes the same trace and summary.json as ev4wd-sim (common/sim: Ledger, make_summary, TraceWriter).
//
// No sample lost: reliable readers with KEEP_ALL history; the writers keep a deep history (shell.hpp). The step
// assembly (which parts step k needs, gaps, a lost or rejoining wheel, late samples, complete steps, the energy
// balance) is RecordAssembler's (common/sim/record_assembler.hpp); the intake (recorder/record_intake.hpp) feeds it
// the DDS samples, with the mask of wheels whose WheelState writer is alive and each WheelState's writer; this file
// writes what it assembled. A summary built on missing samples says so in its "recorder" block and in a top-level
// "warning"; in lockstep the recorder then exits non-zero.
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>

#include "recorder/record_intake.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "sim/record_assembler.hpp"
#include "sim/summary.hpp"
#include "sim/trace.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

class Recorder {
 public:
  Recorder(const ServiceOptions& o, ServiceShell& shell, std::string out_dir, bool trace, int trace_every)
      : o_(o),
        cfg_(make_sim_config(o)),
        out_dir_(std::move(out_dir)),
        assembler_(assembler_config(cfg_, !lockstep(o)),
                   [this](const StepRecord& r, bool complete) { on_record(r, complete); }),
        intake_(shell, !lockstep(o), &Recorder::on_data, this),
        listener_(&Recorder::on_data, this) {
    std::filesystem::create_directories(out_dir_);
    if (trace) {
      trace_ = std::make_unique<TraceWriter>(out_dir_ + "/trace.csv", "", trace_every);
    }
  }

  [[nodiscard]] bool matched() const { return intake_.matched(o_); }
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
  [[nodiscard]] const rt::OwnStallTracker& own_stalls() const { return intake_.own_stalls(); }

  void start() {
    {
      std::lock_guard lock(mutex_);
      t0_ = std::chrono::steady_clock::now();
      started_ = true;
    }
    for (const dds::Entity* r : intake_.readers()) {
      listener_.attach(*r);  // WheelState: woken by the WriterMonitor's listener
    }
    on_data(0, this);
  }

  void stop_listening() {
    std::lock_guard lock(mutex_);
    started_ = false;
    for (const dds::Entity* r : intake_.readers()) {
      dds::DataListener::detach(*r);
    }
  }

  /// Takes what arrived and emits the steps it completes; called periodically too, so that steps waiting only for
  /// a wheel that was lost meanwhile are emitted even when nothing else arrives.
  void poll() {
    std::lock_guard lock(mutex_);
    if (started_) {
      intake_.drain(assembler_);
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
    SummaryMeta meta = summary_meta(cfg_, o_.strategy, wall);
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
  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<Recorder*>(arg);
    std::lock_guard lock(self->mutex_);
    if (self->started_) {
      self->intake_.drain(self->assembler_);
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

  const ServiceOptions& o_;
  SimConfig cfg_;
  std::string out_dir_;
  std::unique_ptr<TraceWriter> trace_;
  RecordAssembler assembler_;
  RecordIntake intake_;  ///< the readers, the wheels' liveliness, own stalls: samples into the assembler
  dds::DataListener listener_;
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

// ev4wd-motion: the maneuver (driver), the reference model and the vehicle dynamics controller as a DDS service.
// A thin shell over MotionController (control/motion.hpp): VehicleState(k) in, MotionDemand(k) out.
// lockstep: woken by listener on every VehicleState. realtime: own 1 kHz timer, latest VehicleState, and the latest
// AllocatorStatus: when the allocator is degraded and saturated, the speed reference is governed (docs/faults.md).
#include <mutex>

#include "alloc/strategy.hpp"
#include "control/motion.hpp"
#include "runtime/intake.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "runtime/ticks.hpp"
#include "sim/stages.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

class MotionShell {
 public:
  MotionShell(const ServiceOptions& o, ServiceShell& shell)
      : o_(o),
        shell_(shell),
        cfg_(make_sim_config(o)),
        motion_(cfg_.vehicle, cfg_.maneuver, cfg_.motion),
        steps_(steps_total(cfg_)),
        vs_topic_(shell.participant(), shell.clock()),
        md_topic_(shell.participant(), shell.clock()),
        md_writer_(shell.participant(), md_topic_, recorded_writer_spec(dds::TopicKind::kMotionDemand, shell.clock()),
                   "motion"),
        vs_reader_(shell.participant(), vs_topic_),
        listener_(&MotionShell::on_data, this) {
    if (!lockstep(o_)) {
      as_topic_ = dds::Topic<ev4wd_AllocatorStatus>(shell.participant(), shell.clock());
      as_reader_ = dds::Reader<ev4wd_AllocatorStatus>(shell.participant(), as_topic_);
    }
  }

  [[nodiscard]] bool matched() const {
    return md_writer_.matched_peer_readers() >= 2 + (o_.recorder ? 1 : 0) && vs_reader_.matched_writers() >= 1;
  }
  [[nodiscard]] std::uint64_t step() const {
    std::lock_guard lock(mutex_);
    return k_;
  }
  [[nodiscard]] bool done() const { return step() >= steps_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }

  void start_lockstep() {
    listener_.attach(vs_reader_);
    on_data(0, this);  // a VehicleState that arrived before the listener was attached
  }
  void stop_listening() { dds::DataListener::detach(vs_reader_); }

  void run_realtime(const ev4wd_RunControl& start, RealtimeReport& report) {
    report.add_hop("wake_late", &wake_late_);
    report.set_own_stalls(&stall_);
    LoopTicks ticks(start, cfg_.ts_s, o_, wake_late_);
    const PeriodicTimer& timer = ticks.timer();
    stall_ = rt::OwnStallTracker(own_stall_config(timer.period_ns()));
    // A restarted motion process joins at the run's current step (its reference model starts anew from there).
    for (std::uint64_t k = ticks.join(steps_, shell_); k < steps_; ++k) {
      ticks.sleep_until(k);
      if (stop_due(k, shell_)) {
        break;
      }
      // Motion judges no liveliness: its own stalls are measured and reported (the demand it missed is caught up).
      if (stall_.tick(k, timer.due_ns(k), now_ns())) {
        stall_log_.log(stall_.last(), "");
      }
      std::lock_guard lock(mutex_);
      take_valid(vs_reader_, log_, rejected_, [&](const ev4wd_VehicleState& v) {
        latest_ = v;
        have_state_ = true;
      });
      // The allocator's word on its last step: a new status that says degraded and saturated governs the speed
      // reference (an old one, or none, does not: a dead allocator is the wheels' and the launcher's business).
      ev4wd_AllocatorStatus a{};
      feedback_ = AllocationFeedback{};
      while (as_reader_.take_one(a) == 1) {
        // Only a status computed after the last correction reached the allocator (its step after the motion step
        // that made it): an older one speaks of a demand already corrected, and would be counted twice.
        if (a.step + 1 > status_step_ && a.step > governed_at_step_ && std::isfinite(a.fx_unallocated_n)) {
          status_step_ = a.step + 1;
          const std::uint32_t both = alloc_status::kDegraded | alloc_status::kSaturated;
          feedback_.govern = (a.status & both) == both;
          feedback_.fx_unallocated_n = a.fx_unallocated_n;
        }
      }
      governed_steps_ += feedback_.govern ? 1U : 0U;
      governed_at_step_ = feedback_.govern ? k : governed_at_step_;
      if (have_state_) {
        k_ = k;
        compute(latest_);
      }
      k_ = k + 1;
    }
    report.stop();
    spdlog::info(
        "real time: {} late ticks (> 1 period); speed reference governed in {} steps, largest offset {:.3f} m/s",
        ticks.late_ticks(), governed_steps_, max_offset_m_s_);
  }

 private:
  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<MotionShell*>(arg);
    std::lock_guard lock(self->mutex_);
    take_valid(self->vs_reader_, self->log_, self->rejected_, [self](const ev4wd_VehicleState& v) {
      if (v.step != self->k_) {
        self->log_.warn("VehicleState step {} ignored (expecting {})", v.step, self->k_);
        return;
      }
      self->compute(v);
      ++self->k_;
    });
  }

  // caller holds mutex_: the motion stage Simulation::step runs (sim/stages.hpp)
  void compute(const ev4wd_VehicleState& v) {
    const MotionDemandOut d = stage::motion(motion_, state_, k_, cfg_.ts_s, to_model(v), feedback_);
    max_offset_m_s_ = std::max(max_offset_m_s_, std::abs(state_.speed_ref_offset_m_s));
    ev4wd_MotionDemand m = to_idl(d, k_, k_ + 1 >= steps_);
    m.stamp_ns = now_ns();
    write_logged(md_writer_, m, log_);
    md_writer_.flush();
  }

  const ServiceOptions& o_;
  ServiceShell& shell_;
  SimConfig cfg_;
  MotionController motion_;
  MotionState state_{};
  std::uint64_t steps_;
  dds::Topic<ev4wd_VehicleState> vs_topic_;
  dds::Topic<ev4wd_MotionDemand> md_topic_;
  dds::Writer<ev4wd_MotionDemand> md_writer_;
  dds::Reader<ev4wd_VehicleState> vs_reader_;
  dds::Topic<ev4wd_AllocatorStatus> as_topic_;  ///< real time only
  dds::Reader<ev4wd_AllocatorStatus> as_reader_;
  AllocationFeedback feedback_{};
  std::uint64_t status_step_ = 0;  ///< 1 + the step of the last AllocatorStatus used
  std::uint64_t governed_steps_ = 0;
  std::uint64_t governed_at_step_ = 0;  ///< the motion step of the last correction
  double max_offset_m_s_ = 0.0;
  dds::DataListener listener_;
  mutable std::mutex mutex_;
  std::uint64_t k_ = 0;
  ev4wd_VehicleState latest_{};
  bool have_state_ = false;
  std::uint64_t rejected_ = 0;
  RateLimitedLog log_;
  rt::LatencyHistogram wake_late_;  ///< real time: how late each tick's wake-up was
  rt::OwnStallTracker stall_;       ///< real time: this process's own stalls
  OwnStallLog stall_log_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-motion: driver, reference model and vehicle dynamics controller as a DDS service"};
  ServiceOptions o;
  add_common_options(app, o);
  CLI11_PARSE(app, argc, argv);
  return serve("motion", o, [&] {
    ServiceShell shell("motion", ev4wd_ROLE_MOTION, {0}, o);
    MotionShell motion(o, shell);
    spdlog::info("scenario {}, {} steps, mode {}, domain {}", o.scenario, motion.steps(), o.mode, o.domain_id);
    const RunOutcome run = run_steps(shell, motion, o);
    return finish_run(shell, run, motion.step(), motion.rejected());
  });
}

// ev4wd-allocator: the central torque allocator with every registered strategy (the online MPC embedded) as a DDS
// service. A thin shell over AllocationStrategy (alloc/strategy.hpp): MotionDemand(k), VehicleState(k) and the
// four WheelState(k) in; one WheelCommand per wheel (each on that wheel's own topic) and AllocatorStatus(k) out.
//
// The wheel feedback is what ev4wd-sim gives the strategy: measured currents and last mean torque from the
// WheelState, the speed from VehicleState, and the drive's torque limits at that speed (evaluated from the same
// drive model the wheel integrates; the wheel's own published limits are at the speed of its last step).
//
// lockstep: woken by listener; acts on step k once all inputs for k are in. Wheels are always counted alive (a
//           lost wheel is a fault injected as scenario data; a liveliness loss is reported as a run fault).
// realtime: own 1 kHz timer; at each tick waits (bounded by --input-wait-us) for the wheel states of this tick,
//           then allocates over the wheels that are alive (WriterMonitor), fresh (Staleness) and admitted
//           (wheelset/wheel_set.hpp: the rejoin rule, own stalls, drive faults, the wheel-loss log).
#include <array>
#include <mutex>

#include "alloc/strategy.hpp"
#include "control/wheel_fault.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "sim/summary.hpp"
#include "wheelset/wheel_set.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

constexpr std::uint64_t kTelemetryBatch = 16;

class AllocatorShell {
 public:
  /// Real time: what starts a tick. kTimer: the tick's timer, then a wait for the tick's four WheelStates;
  /// kStates: the fourth WheelState itself (a waitset; no timer).
  enum class Wake { kTimer, kStates };

  AllocatorShell(const ServiceOptions& o, ServiceShell& shell, double input_wait_us, DegradedPolicy policy,
                 Wake wake = Wake::kTimer)
      : o_(o),
        wake_(wake),
        shell_(shell),
        cfg_(make_sim_config(o)),
        strategy_(make_strategy(cfg_.strategy,
                                StrategyContext{cfg_.vehicle, cfg_.ts_s, cfg_.map_path, cfg_.strategy_options})),
        steps_(steps_total(cfg_)),
        input_wait_us_(input_wait_us),
        vs_topic_(shell.participant(), shell.clock()),
        md_topic_(shell.participant(), shell.clock()),
        ws_topic_(shell.participant(), shell.clock()),
        as_topic_(shell.participant(), shell.clock()),
        as_writer_(shell.participant(), as_topic_,
                   recorded_writer_spec(dds::TopicKind::kAllocatorStatus, shell.clock()), "allocator"),
        vs_reader_(shell.participant(), vs_topic_),
        md_reader_(shell.participant(), md_topic_),
        ws_reader_(shell.participant(), ws_topic_),
        ws_writers_(ws_reader_),
        listener_(&AllocatorShell::on_data, this),
        monitor_(ws_reader_, &AllocatorShell::on_data, this),
        liveliness_(monitor_) {
    strategy_->set_degraded_policy(policy);
    for (std::size_t w = 0; w < kWheels; ++w) {
      units_.emplace_back(cfg_.vehicle.drives[w], cfg_.wheel);
      cmd_topics_[w] = dds::Topic<ev4wd_WheelCommand>(shell.participant(),
                                                      dds::qos_spec(dds::TopicKind::kWheelCommand, shell.clock()),
                                                      wheel_command_topic_name(w).c_str());
      cmd_writers_[w] = dds::Writer<ev4wd_WheelCommand>(shell.participant(), cmd_topics_[w], "allocator");
    }
  }

  [[nodiscard]] bool matched() const {
    for (const auto& wr : cmd_writers_) {
      if (wr.matched_peer_readers() < 1) {
        return false;
      }
    }
    return as_writer_.matched_peer_readers() >= (o_.recorder ? 1 : 0) && vs_reader_.matched_writers() >= 1 &&
           md_reader_.matched_writers() >= 1 && ws_reader_.matched_writers() >= o_.wheel_writers;
  }
  /// Discovery: what is not matched yet (start-up log). The start barrier counts matched endpoints only: a
  /// liveliness lease that lapses on a loaded machine must not hold the start (it did: 50 ms leases flap there).
  [[nodiscard]] std::string pending() const {
    std::string s;
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (cmd_writers_[w].matched_peer_readers() < 1) {
        s += fmt::format(" {} reader (wheel {});", wheel_command_topic_name(w), kWheelNames[w]);
      }
    }
    if (as_writer_.matched_peer_readers() < (o_.recorder ? 1 : 0)) {
      s += " AllocatorStatus reader (recorder);";
    }
    if (vs_reader_.matched_writers() < 1) {
      s += " VehicleState writer (plant);";
    }
    if (md_reader_.matched_writers() < 1) {
      s += " MotionDemand writer (motion);";
    }
    if (ws_reader_.matched_writers() < o_.wheel_writers) {
      s += fmt::format(" WheelState writers: {} of {};", ws_reader_.matched_writers(), o_.wheel_writers);
    }
    return s.empty() ? "nothing" : s;
  }
  /// Lockstep: the inputs of step k not yet in (ServiceStatus.waiting_for).
  [[nodiscard]] std::uint32_t waiting() const {
    std::lock_guard lock(mutex_);
    if (k_ >= steps_) {
      return 0;
    }
    std::uint32_t m = have_vs_ && vs_.step == k_ ? 0U : waiting::kVehicleState;
    m |= have_md_ && md_.step == k_ ? 0U : waiting::kMotionDemand;
    const std::uint32_t wheels = wheels_at(k_);
    for (std::size_t w = 0; w < kWheels; ++w) {
      m |= ((wheels >> w) & 1U) != 0 ? 0U : (waiting::kWheelState0 << w);
    }
    return m;
  }
  [[nodiscard]] std::uint64_t step() const {
    std::lock_guard lock(mutex_);
    return k_;
  }
  /// Also, in lockstep, where the run waits here: a lost wheel is reported (a dead wheel sends nothing that would
  /// wake the listener).
  [[nodiscard]] bool done() {
    std::lock_guard lock(mutex_);
    if (started_ && lockstep(o_)) {
      check_lockstep_wheels();
    }
    return k_ >= steps_;
  }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }
  [[nodiscard]] std::uint64_t liveliness_lapses() const { return liveliness_lapses_; }

  /// Real time: which wheels were lost or left out of the allocation, and when (JSON, at the end of the run; the
  /// launcher merges it into summary.json).
  void write_wheel_losses(const std::string& path) const {
    std::lock_guard lock(mutex_);
    write_json_file(path, wheel_set_.losses().json());
  }

  /// The strategy's run statistics (ev4wd-sim's "strategy_diagnostics"), as JSON, at the end of the run.
  void write_diagnostics(const std::string& path) const {
    nlohmann::json j = nlohmann::json::object();
    std::lock_guard lock(mutex_);
    for (const auto& [key, value] : strategy_->diagnostics()) {
      j[key] = value;
    }
    write_json_file(path, j);
  }

  void start_lockstep() {
    {
      std::lock_guard lock(mutex_);
      started_ = true;
    }
    listener_.attach(vs_reader_);
    listener_.attach(md_reader_);
    on_data(0, this);  // inputs that arrived before the listeners were attached
  }

  void stop_listening() {
    std::lock_guard lock(mutex_);
    started_ = false;
    dds::DataListener::detach(vs_reader_);
    dds::DataListener::detach(md_reader_);
  }

  void run_realtime(const ev4wd_RunControl& start, RealtimeReport& report) {
    report.add_hop("state_to_allocator", &budget_.state_to_allocator);
    report.add_hop("allocator_to_solve", &budget_.allocator_to_solve);
    report.add_hop("solve", &budget_.solve);
    report.add_hop("solve_to_command", &budget_.solve_to_command);
    report.add_hop("command_write", &budget_.command_write);
    report.add_hop("allocator_wait", &budget_.allocator_wait);
    report.add_hop("wake_late", &budget_.wake_late);
    report.set_own_stalls(&stall_);
    dds::WaitSet ws(shell_.participant());
    dds::ReadCondition cond(ws_reader_, DDS_ANY_STATE);
    ws.attach(cond, 1);
    const PeriodicTimer timer(start.stamp_ns, static_cast<int64_t>(std::llround(cfg_.ts_s * 1e9)),
                              static_cast<int64_t>(o_.phase_us * 1e3));
    stall_ = rt::OwnStallTracker(own_stall_config(timer.period_ns()));
    std::array<dds_attach_t, 1> triggered{};
    std::uint64_t incomplete = 0;
    const std::uint64_t k0 = std::min(timer.next_tick(now_ns()), steps_);
    if (k0 > 0) {
      shell_.set_joined_at_step(k0);
      spdlog::warn("joined the real-time run in progress at step {}", k0);
    }
    for (std::uint64_t k = k0; k < steps_; ++k) {
      if (wake_ == Wake::kTimer) {
        budget_.wake_late.add_ns(timer.sleep_until_tick(k));
      }
      // kStates: no timer; the wait below blocks until the tick's fourth WheelState arrives (bounded as with the
      // timer). A tick's states cannot exist before its tick, so the loop never runs ahead of the wheels.
      const int64_t woken_ns = now_ns();
      if ((k & 127U) == 0 && shell_.stop_requested()) {
        break;
      }
      const int64_t wait_end = timer.due_ns(k) + static_cast<int64_t>(input_wait_us_ * 1e3);
      // Not held while waiting: the heartbeat thread (SCHED_OTHER) reads the step under it, and a SCHED_FIFO loop
      // that re-locks at once would keep it out (with --wake states the launcher saw the allocator as hung).
      std::unique_lock lock(mutex_);
      std::uint32_t have = 0;
      for (;;) {
        take_inputs(/*realtime=*/true);
        have = 0;
        for (std::size_t w = 0; w < kWheels; ++w) {
          have |= ws_[w].step >= k + 1 ? (1U << w) : 0U;  // published by the wheel at its tick k
        }
        const std::uint32_t expected = wheels_alive();
        if ((have & expected) == expected) {
          break;
        }
        const int64_t left = wait_end - now_ns();
        if (left <= 0) {
          ++incomplete;
          ++deadline_misses_;
          break;
        }
        lock.unlock();
        ws.wait(triggered, left);
        lock.lock();
      }
      if (wake_ == Wake::kStates && now_ns() < timer.due_ns(k)) {
        // Never ahead of the wheels' tick (when no wheel is expected, e.g. every liveliness lapsed at once, the
        // wait above ends at once): paced by the timer then.
        lock.unlock();
        budget_.wake_late.add_ns(timer.sleep_until_tick(k));
        lock.lock();
      }
      budget_.allocator_wait.add_ns(now_ns() - woken_ns);
      k_ = k;
      // Liveliness is read before the clock: a stop between the two shows as a gap of this tick (own stall).
      const std::uint32_t seen_live = wheels_alive();
      const int64_t now = now_ns();
      if (stall_.tick(k, timer.due_ns(k), now)) {
        wheel_set_.losses().own_stall_began(stall_.last());
      }
      // Which wheels are allocated over (WheelSet: liveliness, freshness, own stalls, drive faults, rejoins).
      // Freshness is judged on this process's running time (the gap not counted): a wheel that died inside the
      // stall is stale 5 periods after it, as without one; a live one has sent states that are taken at once.
      WheelSighting seen;
      seen.k = k;
      seen.now_ns = now;
      seen.seen_live = seen_live;
      seen.recovering = stall_.recovering(now);
      seen.seen_fresh = staleness_.fresh_mask_by_time(now, 5 * timer.period_ns());
      for (std::size_t w = 0; w < kWheels; ++w) {
        const bool f = staleness_.seen(w) && stall_.running_age_ns(staleness_.last_ns(w), now) <= 5 * timer.period_ns();
        seen.fresh |= f ? (1U << w) : 0U;
        seen.state_step[w] = ws_[w].step;
        seen.state_health[w] = ws_[w].health;
      }
      seen.last_stall = stall_.last();
      const WheelChoice choice = wheel_set_.tick(seen);
      const std::uint32_t alive = choice.alive;
      const std::uint32_t stuck = choice.stuck;
      ramp_ = wheel_set_.ramp();
      if (have_vs_ && have_md_) {
        compute(alive, stuck);
      } else {
        publish_waiting(alive);
      }
      k_ = k + 1;
    }
    report.stop();
    report.add_count("allocator_incomplete_ticks", incomplete);
    spdlog::info(
        "real time: {} ticks with wheel states incomplete after {:.0f} us; {} ticks with every wheel stale "
        "(stall: the previous wheel set kept)",
        incomplete, input_wait_us_, wheel_set_.losses().stall_ticks());
  }

 private:
  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<AllocatorShell*>(arg);
    if (!lockstep(self->o_)) {
      return;  // real time: the loop takes; never block Cyclone's receive thread on our mutex
    }
    std::lock_guard lock(self->mutex_);
    if (!self->started_) {
      return;
    }
    self->take_inputs(/*realtime=*/false);
    self->check_lockstep_wheels();
    while (self->k_ < self->steps_ && self->have_vs_ && self->have_md_ && self->vs_.step == self->k_ &&
           self->md_.step == self->k_ && self->wheels_at(self->k_) == 0xFU) {
      self->compute(0xFU, 0U);
      ++self->k_;
    }
  }

  // caller holds mutex_. Lockstep: a liveliness lapse of a wheel is counted and logged, never a fault. Lockstep
  // time is logical: on a loaded machine a live wheel's 50 ms lease lapses and comes back (gaps of 343 ms were
  // seen), and a slow machine must make the run slower, not wrong. Whether a wheel process is gone is known to the
  // launcher by its PID, and a hung one stops the run's progress (the launcher's progress watchdog).
  void check_lockstep_wheels() {
    const std::uint32_t live = wheels_alive();
    if (live != 0xFU && last_live_ == 0xFU) {
      ++liveliness_lapses_;
      log_.warn("lockstep: liveliness of wheel {} lapsed at step {} (counted; lockstep waits for its states)",
                wheel_list(0xFU & ~live), k_);
    }
    last_live_ = live;
  }

  /// Bit w set if a WheelState writer naming wheel w is alive (WriterMonitor).
  [[nodiscard]] std::uint32_t wheels_alive() const { return liveliness_.mask(); }

  [[nodiscard]] std::uint32_t wheels_at(std::uint64_t k) const {
    std::uint32_t m = 0;
    for (std::size_t w = 0; w < kWheels; ++w) {
      m |= have_ws_[w] && ws_[w].step == k ? (1U << w) : 0U;
    }
    return m;
  }

  // caller holds mutex_. Lockstep keeps samples of step >= k (never an older one); real time keeps the latest.
  void take_inputs(bool realtime) {
    ev4wd_VehicleState v{};
    while (vs_reader_.take_one(v) == 1) {
      if (!valid(v)) {
        ++rejected_;
        log_.warn("VehicleState step {} dropped: non-finite field", v.step);
      } else if (realtime || v.step >= k_) {
        vs_ = v;
        have_vs_ = true;
      }
    }
    ev4wd_MotionDemand d{};
    while (md_reader_.take_one(d) == 1) {
      if (!valid(d)) {
        ++rejected_;
        log_.warn("MotionDemand step {} dropped: non-finite field", d.step);
      } else if (realtime || d.step >= k_) {
        md_ = d;
        have_md_ = true;
      }
    }
    ev4wd_WheelState s{};
    dds_sample_info_t info{};
    while (ws_reader_.take_one(s, &info) == 1) {
      if (!valid(s)) {
        ++rejected_;
        log_.warn("WheelState (wheel {}) step {} dropped: non-finite field or wheel out of range", s.wheel, s.step);
      } else if (!ws_writers_.speaks_for(info.publication_handle, s.wheel)) {
        ++rejected_;
        log_.warn("WheelState (wheel {}) step {} dropped: its writer does not write that wheel's partition", s.wheel,
                  s.step);
      } else if (realtime || s.step >= k_) {
        ws_[s.wheel] = s;
        have_ws_[s.wheel] = true;
        const int64_t t = now_ns();
        staleness_.mark(s.wheel, t, s.step);
        if (realtime) {
          budget_.state_to_allocator.add_interval_ns(s.stamp_ns, t);
          budget_.last_state_taken_ns = t;
        }
      }
    }
  }

  // caller holds mutex_: exactly Simulation::step's allocator part. Real time also: `stuck` wheels are known
  // disturbances (torque_fixed), a derated wheel's limits are cut to the fraction it reports.
  void compute(std::uint32_t alive, std::uint32_t stuck) {
    // The allocation stage Simulation::step runs (sim/stages.hpp), from the samples of step k_.
    PerWheel<stage::WheelReport> reports{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      reports[w] = to_report(ws_[w]);
    }
    AllocationInput in =
        stage::allocation_input(k_, cfg_.ts_s, cfg_.maneuver.mu, to_demand(md_), to_measurement(vs_), reports, units_);
    bool degraded = false;
    for (std::size_t w = 0; w < kWheels; ++w) {
      WheelFeedback& f = in.wheels[w];
      f.limits.max_nm *= ramp_[w];  // 1 except while a rejoined wheel's share ramps up (real time)
      f.limits.min_nm *= ramp_[w];
      f.alive = ((alive >> w) & 1U) != 0;
      if (!lockstep(o_)) {
        const double fraction = derate_fraction(ws_[w].health);
        if (fraction < 1.0) {
          f.limits.max_nm *= fraction;
          f.limits.min_nm *= fraction;
          degraded = true;
        }
        if (((stuck >> w) & 1U) != 0) {
          f.alive = true;
          f.torque_fixed = true;
          degraded = true;
        }
      }
    }
    const int64_t solve_start_ns = lockstep(o_) ? 0 : now_ns();
    AllocationOutput out = strategy_->allocate(in);
    if (!lockstep(o_)) {
      budget_.solve_end_ns = now_ns();
      if (budget_.last_state_taken_ns != 0) {  // none before the first WheelState
        budget_.allocator_to_solve.add_ns(solve_start_ns - budget_.last_state_taken_ns);
      }
      budget_.solve.add_ns(budget_.solve_end_ns - solve_start_ns);
    }
    if (degraded || (!lockstep(o_) && alive != 0xFU)) {
      out.status |= alloc_status::kDegraded;
    }
    publish(out, alive);
  }

  // caller holds mutex_. Real time, before the first VehicleState and MotionDemand: zero torque to every wheel and a
  // status saying so (kNoInputs), so that every step has its AllocatorStatus and the recorder need not wait for it.
  void publish_waiting(std::uint32_t alive) {
    AllocationOutput a;
    for (std::size_t w = 0; w < kWheels; ++w) {
      a.commands[w].mode = WheelMode::kTorque;
      a.commands[w].torque_nm = 0.0;
    }
    a.status = alloc_status::kNoInputs;
    publish(a, alive);
  }

  // caller holds mutex_: the commands and the status of step k_
  void publish(const AllocationOutput& a, std::uint32_t alive) {
    const int64_t stamp = now_ns();
    double latency_us = 0.0;
    std::uint32_t wheel_misses = 0;
    for (std::size_t w = 0; w < kWheels; ++w) {
      ev4wd_WheelCommand c = to_idl(a.commands[w], w, k_);
      c.stamp_ns = stamp;
      c.state_stamp_ns = ws_[w].stamp_ns;
      const dds_return_t rc = cmd_writers_[w].write(c);
      if (rc < 0) {
        log_.warn("WheelCommand write failed: {}", dds::retcode_name(rc));
      }
      latency_us = std::max(latency_us, ws_[w].loop_latency_us);
      wheel_misses += ws_[w].deadline_misses;
    }
    for (auto& wr : cmd_writers_) {
      wr.flush();
    }
    if (!lockstep(o_)) {
      if (budget_.solve_end_ns != 0) {
        budget_.solve_to_command.add_ns(stamp - budget_.solve_end_ns);
        budget_.solve_end_ns = 0;
      }
      budget_.command_write.add_ns(now_ns() - stamp);
    }
    ev4wd_AllocatorStatus st = to_idl(a, k_);
    st.stamp_ns = stamp;
    st.wheels_alive_mask = static_cast<std::uint16_t>(alive);
    st.rejected_inputs = static_cast<std::uint32_t>(rejected_);
    st.deadline_misses = static_cast<std::uint32_t>(deadline_misses_) + wheel_misses;
    st.loop_latency_us = latency_us;
    const dds_return_t rc = as_writer_.write(st);
    if (rc < 0) {
      log_.warn("AllocatorStatus write failed: {}", dds::retcode_name(rc));
    }
    // Telemetry (recorder, spy): with batched writes (lockstep) sent every kTelemetryBatch steps, in one packet.
    if ((k_ + 1) % kTelemetryBatch == 0 || k_ + 1 >= steps_) {
      as_writer_.flush();
    }
  }

  const ServiceOptions& o_;
  Wake wake_;
  ServiceShell& shell_;
  SimConfig cfg_;
  std::unique_ptr<AllocationStrategy> strategy_;
  std::vector<WheelUnit> units_;
  std::uint64_t steps_;
  double input_wait_us_;
  dds::Topic<ev4wd_VehicleState> vs_topic_;
  dds::Topic<ev4wd_MotionDemand> md_topic_;
  dds::Topic<ev4wd_WheelState> ws_topic_;
  dds::Topic<ev4wd_AllocatorStatus> as_topic_;
  std::array<dds::Topic<ev4wd_WheelCommand>, kWheels> cmd_topics_;
  std::array<dds::Writer<ev4wd_WheelCommand>, kWheels> cmd_writers_;
  dds::Writer<ev4wd_AllocatorStatus> as_writer_;
  dds::Reader<ev4wd_VehicleState> vs_reader_;
  dds::Reader<ev4wd_MotionDemand> md_reader_;
  dds::Reader<ev4wd_WheelState> ws_reader_;
  dds::WheelWriters ws_writers_;  ///< a wheel's state counts only from a writer in that wheel's partition
  dds::DataListener listener_;
  mutable std::mutex mutex_;
  bool started_ = false;
  dds::WriterMonitor monitor_;
  WheelLiveliness liveliness_;
  WheelSet wheel_set_;         ///< real time: the wheels allocated over, their losses and rejoins
  rt::OwnStallTracker stall_;  ///< real time: this process's own stalls
  dds::Staleness<kWheels> staleness_;
  std::uint64_t k_ = 0;
  ev4wd_VehicleState vs_{};
  ev4wd_MotionDemand md_{};
  PerWheel<ev4wd_WheelState> ws_{};
  bool have_vs_ = false;
  bool have_md_ = false;
  PerWheel<bool> have_ws_{};
  std::uint64_t rejected_ = 0;
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t liveliness_lapses_ = 0;  ///< lockstep: liveliness lapses of live wheels (counted, not faults)
  std::uint32_t last_live_ = 0xFU;
  PerWheel<double> ramp_{1.0, 1.0, 1.0, 1.0};  ///< real time: the rejoin ramp (WheelAdmission::ramp)
  RateLimitedLog log_;
  /// Real time: the allocator's part of the loop budget (docs/summary-json.md, realtime.loop_budget); stamps on
  /// CLOCK_MONOTONIC, as the wheels' WheelState.stamp_ns.
  struct Budget {
    rt::LatencyHistogram state_to_allocator;  ///< WheelState written (its stamp_ns) -> taken here, every state
    rt::LatencyHistogram allocator_to_solve;  ///< the tick's last WheelState taken -> solve start
    rt::LatencyHistogram solve;               ///< strategy_->allocate
    rt::LatencyHistogram solve_to_command;    ///< solve end -> WheelCommand stamp_ns (before the first write)
    rt::LatencyHistogram command_write;       ///< the four WheelCommands written and flushed
    rt::LatencyHistogram allocator_wait;      ///< woken -> the tick's inputs complete (or the wait given up)
    rt::LatencyHistogram wake_late;           ///< tick due -> woken
    int64_t last_state_taken_ns = 0;
    int64_t solve_end_ns = 0;
  } budget_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-allocator: the central torque allocator (every strategy, MPC embedded) as a DDS service"};
  ServiceOptions o;
  double input_wait_us = 400.0;
  bool list = false;
  std::string diagnostics_file;
  std::string wheel_losses_file;
  std::string policy = "mz-first";
  add_common_options(app, o);
  app.add_option("--degraded-policy", policy,
                 "what a demand the wheels cannot meet gives up first: mz-first (keep the yaw moment, lose speed), "
                 "fx-first or proportional (docs/faults.md)")
      ->check(CLI::IsMember({"mz-first", "fx-first", "proportional"}))
      ->capture_default_str();
  app.add_option("--diagnostics-file", diagnostics_file, "write the strategy's run statistics (JSON) at the end");
  app.add_option("--wheel-losses-file", wheel_losses_file,
                 "real time: write which wheels were lost or left out of the allocation, and when (JSON) at the end");
  app.add_option("--input-wait-us", input_wait_us,
                 "real time: how long after its tick the allocator waits for the wheel states of that tick")
      ->capture_default_str();
  std::string wake = "timer";
  app.add_option("--wake", wake,
                 "real time: what starts a tick: timer (the tick's timer, then a wait of up to --input-wait-us for "
                 "the four WheelStates) or states (the fourth WheelState of the tick, through a waitset)")
      ->check(CLI::IsMember({"timer", "states"}))
      ->capture_default_str();
  app.add_flag("--list", list, "list strategies, then exit");
  CLI11_PARSE(app, argc, argv);
  if (list) {
    for (const auto& n : strategy_names()) {
      std::printf("%s\n", n.c_str());
    }
    return 0;
  }
  return serve("allocator", o, [&] {
    ServiceShell shell("allocator", ev4wd_ROLE_ALLOCATOR, {0}, o);
    AllocatorShell alloc(o, shell, input_wait_us, parse_degraded_policy(policy),
                         wake == "states" ? AllocatorShell::Wake::kStates : AllocatorShell::Wake::kTimer);
    spdlog::info("strategy {}, scenario {}, {} steps, mode {}, domain {}", o.strategy, o.scenario, alloc.steps(),
                 o.mode, o.domain_id);
    const RunOutcome run = run_steps(shell, alloc, o);
    if (run != RunOutcome::kNotStarted && !diagnostics_file.empty()) {
      alloc.write_diagnostics(diagnostics_file);
    }
    if (run != RunOutcome::kNotStarted && !wheel_losses_file.empty() && !lockstep(o)) {
      alloc.write_wheel_losses(wheel_losses_file);
    }
    if (alloc.liveliness_lapses() > 0) {
      spdlog::warn("lockstep: {} liveliness lapses of live wheels (counted, not faults)", alloc.liveliness_lapses());
    }
    return finish_run(shell, run, alloc.step(), alloc.rejected());
  });
}

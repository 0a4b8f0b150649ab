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
#include <mutex>

#include "alloc/strategy.hpp"
#include "allocator/budget.hpp"
#include "allocator/endpoints.hpp"
#include "allocator/inputs.hpp"
#include "allocator/options.hpp"
#include "allocator/tick_wait.hpp"
#include "allocator/wheel_inputs.hpp"
#include "runtime/intake.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "runtime/ticks.hpp"
#include "sim/summary.hpp"
#include "wheelset/wheel_set.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

class AllocatorShell {
 public:
  using Wake = TickWait::Wake;

  AllocatorShell(const ServiceOptions& o, ServiceShell& shell, double input_wait_us, DegradedPolicy policy, Wake wake)
      : o_(o),
        wake_(wake),
        shell_(shell),
        cfg_(make_sim_config(o)),
        strategy_(make_strategy(cfg_.strategy,
                                StrategyContext{cfg_.vehicle, cfg_.ts_s, cfg_.map_path, cfg_.strategy_options})),
        steps_(steps_total(cfg_)),
        input_wait_us_(input_wait_us),
        io_(shell),
        listener_(&AllocatorShell::on_data, this),
        monitor_(io_.ws_reader, &AllocatorShell::on_data, this),
        liveliness_(monitor_) {
    strategy_->set_degraded_policy(policy);
    for (std::size_t w = 0; w < kWheels; ++w) {
      units_.emplace_back(cfg_.vehicle.drives[w], cfg_.wheel);
    }
  }

  [[nodiscard]] bool matched() const { return io_.matched(o_); }
  /// Discovery: what is not matched yet (start-up log).
  [[nodiscard]] std::string pending() const { return io_.pending(o_); }
  /// Lockstep: the inputs of step k not yet in (ServiceStatus.waiting_for).
  [[nodiscard]] std::uint32_t waiting() const {
    std::lock_guard lock(mutex_);
    return k_ >= steps_ ? 0U : inputs_.waiting(k_);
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
    std::lock_guard lock(mutex_);
    write_json_file(path, diagnostics_json(strategy_->diagnostics()));
  }

  void start_lockstep() {
    {
      std::lock_guard lock(mutex_);
      started_ = true;
    }
    listener_.attach(io_.vs_reader);
    listener_.attach(io_.md_reader);
    on_data(0, this);  // inputs that arrived before the listeners were attached
  }

  void stop_listening() {
    std::lock_guard lock(mutex_);
    started_ = false;
    dds::DataListener::detach(io_.vs_reader);
    dds::DataListener::detach(io_.md_reader);
  }

  void run_realtime(const ev4wd_RunControl& start, RealtimeReport& report) {
    budget_.add_hops(report);
    report.set_own_stalls(&stall_);
    TickWait wait(shell_.participant(), io_.ws_reader, wake_, input_wait_us_);
    LoopTicks ticks(start, cfg_.ts_s, o_, budget_.wake_late);
    const PeriodicTimer& timer = ticks.timer();
    stall_ = rt::OwnStallTracker(own_stall_config(timer.period_ns()));
    std::uint64_t incomplete = 0;
    for (std::uint64_t k = ticks.join(steps_, shell_); k < steps_; ++k) {
      const int64_t woken_ns = wait.wake(k, ticks);
      if (stop_due(k, shell_)) {
        break;
      }
      // Not held while waiting: the heartbeat thread reads the step under it (allocator/tick_wait.hpp).
      std::unique_lock lock(mutex_);
      if (!wait.states(lock, k, ticks, [&] {
            take_inputs(/*realtime=*/true);
            return wheels_alive() & ~inputs_.wheels_of_tick(k);
          })) {
        ++incomplete;
        ++deadline_misses_;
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
      const WheelChoice choice = wheel_set_.tick(sight(k, now, seen_live, stall_, inputs_, timer.period_ns()));
      ramp_ = wheel_set_.ramp();
      if (inputs_.have_vehicle_and_demand()) {
        compute(choice.alive, choice.stuck);
      } else {
        publish_waiting(choice.alive);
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
    while (self->k_ < self->steps_ && self->inputs_.complete_at(self->k_)) {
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

  // caller holds mutex_. Lockstep keeps samples of step >= k (never an older one); real time keeps the latest.
  void take_inputs(bool realtime) {
    take_valid(io_.vs_reader, log_, rejected_, [&](const ev4wd_VehicleState& v) { inputs_.offer(v, k_, realtime); });
    take_valid(io_.md_reader, log_, rejected_, [&](const ev4wd_MotionDemand& d) { inputs_.offer(d, k_, realtime); });
    take_valid_states(io_.ws_reader, io_.ws_writers, log_, rejected_, [&](const ev4wd_WheelState& s) {
      const int64_t t = now_ns();
      if (inputs_.offer(s, k_, realtime, t) && realtime) {
        budget_.state_taken(s.stamp_ns, t);
      }
    });
  }

  // caller holds mutex_: exactly Simulation::step's allocator part. Real time also: `stuck` wheels are known
  // disturbances (torque_fixed), a derated wheel's limits are cut to the fraction it reports.
  void compute(std::uint32_t alive, std::uint32_t stuck) {
    // The allocation stage Simulation::step runs (sim/stages.hpp), from the samples of step k_.
    PerWheel<stage::WheelReport> reports{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      reports[w] = to_report(inputs_.wheels()[w]);
    }
    AllocationInput in = stage::allocation_input(k_, cfg_.ts_s, cfg_.maneuver.mu, to_demand(inputs_.demand()),
                                                 to_measurement(inputs_.vehicle()), reports, units_);
    const bool degraded = apply_wheel_set(in, alive, stuck, ramp_, inputs_.wheels(), !lockstep(o_));
    const int64_t solve_start_ns = lockstep(o_) ? 0 : now_ns();
    AllocationOutput out = strategy_->allocate(in);
    if (!lockstep(o_)) {
      budget_.solved(solve_start_ns, now_ns());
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
    io_.write_commands(a.commands, k_, stamp, inputs_.wheels(), log_);
    if (!lockstep(o_)) {
      budget_.commands_written(stamp, now_ns());
    }
    ev4wd_AllocatorStatus st = to_idl(a, k_);
    st.stamp_ns = stamp;
    st.wheels_alive_mask = static_cast<std::uint16_t>(alive);
    st.rejected_inputs = static_cast<std::uint32_t>(rejected_);
    st.deadline_misses = static_cast<std::uint32_t>(deadline_misses_) + inputs_.wheel_deadline_misses();
    st.loop_latency_us = inputs_.wheel_loop_latency_us();
    io_.write_status(st, k_, steps_, log_);
  }

  const ServiceOptions& o_;
  Wake wake_;
  ServiceShell& shell_;
  SimConfig cfg_;
  std::unique_ptr<AllocationStrategy> strategy_;
  std::vector<WheelUnit> units_;
  std::uint64_t steps_;
  double input_wait_us_;
  AllocatorEndpoints io_;
  dds::DataListener listener_;
  mutable std::mutex mutex_;
  bool started_ = false;
  dds::WriterMonitor monitor_;
  WheelLiveliness liveliness_;
  WheelSet wheel_set_;         ///< real time: the wheels allocated over, their losses and rejoins
  rt::OwnStallTracker stall_;  ///< real time: this process's own stalls
  std::uint64_t k_ = 0;
  AllocatorInputs inputs_;  ///< the step's VehicleState, MotionDemand and WheelStates
  std::uint64_t rejected_ = 0;
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t liveliness_lapses_ = 0;  ///< lockstep: liveliness lapses of live wheels (counted, not faults)
  std::uint32_t last_live_ = 0xFU;
  PerWheel<double> ramp_{1.0, 1.0, 1.0, 1.0};  ///< real time: the rejoin ramp (WheelAdmission::ramp)
  RateLimitedLog log_;
  AllocatorBudget budget_;  ///< real time: the allocator's part of the loop budget
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-allocator: the central torque allocator (every strategy, MPC embedded) as a DDS service"};
  ServiceOptions o;
  AllocatorOptions a;
  add_common_options(app, o);
  add_allocator_options(app, a);
  CLI11_PARSE(app, argc, argv);
  if (a.list) {
    for (const auto& n : strategy_names()) {
      std::printf("%s\n", n.c_str());
    }
    return 0;
  }
  return serve("allocator", o, [&] {
    ServiceShell shell("allocator", ev4wd_ROLE_ALLOCATOR, {0}, o);
    AllocatorShell alloc(o, shell, a.input_wait_us, parse_degraded_policy(a.policy),
                         a.wake == "states" ? TickWait::Wake::kStates : TickWait::Wake::kTimer);
    spdlog::info("strategy {}, scenario {}, {} steps, mode {}, domain {}", o.strategy, o.scenario, alloc.steps(),
                 o.mode, o.domain_id);
    const RunOutcome run = run_steps(shell, alloc, o);
    if (run != RunOutcome::kNotStarted && !a.diagnostics_file.empty()) {
      alloc.write_diagnostics(a.diagnostics_file);
    }
    if (run != RunOutcome::kNotStarted && !a.wheel_losses_file.empty() && !lockstep(o)) {
      alloc.write_wheel_losses(a.wheel_losses_file);
    }
    if (alloc.liveliness_lapses() > 0) {
      spdlog::warn("lockstep: {} liveliness lapses of live wheels (counted, not faults)", alloc.liveliness_lapses());
    }
    return finish_run(shell, run, alloc.step(), alloc.rejected());
  });
}

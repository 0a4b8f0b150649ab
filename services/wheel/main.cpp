// ev4wd-wheel --wheel fl|fr|rl|rr (or a list, e.g. fl,fr,rl,rr: several wheels hosted in one process, one writer
// and identity per wheel): the inverter proxy of one wheel as a DDS service. A thin shell over the wheel host
// (wheelhost/wheel_host.hpp: per wheel an inverter backend, control/inverter.hpp, the simulated PMSM drive behind
// a fault injector), its wheels' DDS endpoints (wheelhost/wheel_endpoints.hpp) and their command intake
// (wheelhost/command_intake.hpp). Inputs: its own WheelCommand topic (ev4wd_WheelCommand_<wheel>) and VehicleState
// (the wheel speed it integrates at, measured at the start of the step). Output: WheelState.
//
// lockstep: publishes WheelState(0) on RUN_START; once WheelCommand(k) and VehicleState(k) are in, steps the unit
//           and publishes WheelState(k + 1) (the state at the start of step k + 1, the mean torque and energies of
//           step k). Woken by listener.
// realtime: own 1 kHz timer; latest command; no fresh command for --command-timeout periods -> the unit's safe
//           ramp to zero torque, flagged in health. Measures the loop latency (its state published -> the command
//           computed from it back here) and counts deadline misses (the loop did not close within one period).
// Self-reported drive faults (torque lost, stuck, derated): the queued signal SIGRTMIN+3 (ev4wd-chaos sends it;
// wheelhost/fault_signal.hpp, control/wheel_fault.hpp) sets the fault; the inverter's FaultInjector obeys it and
// reports it in WheelState.health (docs/faults.md). Without the signal nothing changes.
#include <mutex>
#include <thread>

#include "runtime/intake.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "runtime/ticks.hpp"
#include "wheelhost/command_intake.hpp"
#include "wheelhost/fault_signal.hpp"
#include "wheelhost/hosted_wheel.hpp"
#include "wheelhost/options.hpp"
#include "wheelhost/wheel_endpoints.hpp"
#include "wheelhost/wheel_host.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

class WheelShell {
 public:
  WheelShell(const ServiceOptions& o, ServiceShell& shell, const std::vector<std::size_t>& wheels, int timeout_periods,
             bool one_writer)
      : o_(o),
        shell_(shell),
        cfg_(make_sim_config(o)),
        steps_(steps_total(cfg_)),
        timeout_periods_(timeout_periods),
        listener_(&WheelShell::on_data, this),
        host_(cfg_, wheels),
        io_(shell, host_, one_writer) {
    if (!lockstep(o_)) {
      io_.attach_commands(listener_);  // real time: commands are drained (and counted) from the start
    }
  }

  [[nodiscard]] bool matched() const { return io_.matched(o_); }
  /// Discovery: what is not matched yet (start-up log).
  [[nodiscard]] std::string pending() const { return io_.pending(o_); }
  [[nodiscard]] std::uint64_t step() const {
    std::lock_guard lock(mutex_);
    return step_locked();
  }
  /// Lockstep: what the next step still waits for (ServiceStatus.waiting_for).
  [[nodiscard]] std::uint32_t waiting() const {
    std::lock_guard lock(mutex_);
    const std::uint64_t k = step_locked();
    std::uint32_t m = 0;
    for (const auto& h : io_.wheels) {
      m |= h->drive.k == k && !h->intake.have_cmd ? waiting::kWheelCommand : 0U;
    }
    m |= have_omega_ && omega_step_ >= k ? 0U : waiting::kVehicleState;
    return k >= steps_ ? 0U : m;
  }
  // caller holds mutex_
  [[nodiscard]] std::uint64_t step_locked() const { return host_.next_step(steps_); }
  [[nodiscard]] bool done() const { return step() >= steps_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  /// Samples dropped as invalid (commands and vehicle states, all hosted wheels); read after the run.
  [[nodiscard]] std::uint64_t rejected() const {
    std::lock_guard lock(mutex_);
    std::uint64_t n = rejected_vs_;
    for (const auto& h : io_.wheels) {
      n += h->intake.rejected;
    }
    return n;
  }

  void start_lockstep() {
    {
      std::lock_guard lock(mutex_);
      for (auto& h : io_.wheels) {
        publish(*h, WheelStepOutput{}, 0, 0);
        h->state_writer->flush();
      }
    }
    listener_.attach(io_.vs_reader);
    io_.attach_commands(listener_);
    on_data(0, this);  // inputs that arrived before the listeners were attached
  }

  void stop_listening() {
    dds::DataListener::detach(io_.vs_reader);
    io_.detach_commands();
  }

  void run_realtime(const ev4wd_RunControl& start, RealtimeReport& report) {
    budget_.add_hops(report);
    report.add_hop("wake_late", &wake_late_);
    report.set_own_stalls(&stall_);
    // Commands are taken by listener (attached at construction), so their arrival (and the loop latency) is seen
    // when it happens.
    LoopTicks ticks(start, cfg_.ts_s, o_, wake_late_);
    const PeriodicTimer& timer = ticks.timer();
    const std::uint64_t k0 = std::min(timer.next_tick(now_ns()), steps_);
    if (k0 > 0) {
      rejoin(k0);
    }
    stall_ = rt::OwnStallTracker(own_stall_config(timer.period_ns()));
    for (std::uint64_t k = k0; k < steps_; ++k) {
      ticks.sleep_until(k);
      if (stop_due(k, shell_)) {
        break;
      }
      std::lock_guard lock(mutex_);
      take_vehicle_state(/*realtime=*/true);
      const int64_t now = now_ns();
      // A stall of this process is the allocator's to judge (a hung wheel): measured and reported here.
      if (stall_.tick(k, timer.due_ns(k), now)) {
        stall_log_.log(stall_.last(), "");
      }
      for (auto& h : io_.wheels) {
        const CommandIntake::Applied a = h->intake.at_tick(k, k0, now, timeout_periods_ * timer.period_ns(), budget_);
        h->drive.k = k;
        integrate(*h, a.cmd, omega_[h->w], a.extra_health);
        h->drive.k = k + 1;
      }
      io_.flush_states();
    }
    report.stop();
    io_.detach_commands();
    log_wheel_summary(io_.wheels, steps_);
    spdlog::info("real time: {} late ticks (> 1 period)", ticks.late_ticks());
    if (!stats_file_.empty()) {
      write_wheel_stats(stats_file_, io_.wheels, steps_);
    }
  }

  void set_stats_file(std::string f) { stats_file_ = std::move(f); }
  [[nodiscard]] bool joined_late() const {
    std::lock_guard lock(mutex_);
    return joined_late_;
  }
  /// Bit per ev4wd_CommandMode this wheel accepts; a command in another mode is dropped and counted.
  void set_accepted_modes(std::uint32_t mask) {
    for (auto& h : io_.wheels) {
      h->intake.accepted_modes = mask;
    }
  }

 private:
  // Real time: this process started while the run was going on (a restart, by hand or by systemd): it joins at
  // the run's current step k0 instead of integrating from step 0. An inverter that has just started has its bridge
  // off: zero currents, safe state until the allocator's commands arrive; the wheel speed is the latest
  // VehicleState's (waited for up to 100 ms). WheelState(k0) announces it; the allocator takes it back only after
  // several fresh, healthy states and ramps its share (services/allocator).
  void rejoin(std::uint64_t k0) {
    shell_.set_joined_at_step(k0);
    const int64_t until = now_ns() + 100'000'000;
    std::lock_guard lock(mutex_);
    take_vehicle_state(/*realtime=*/true);
    while (!have_omega_ && now_ns() < until) {
      mutex_.unlock();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      mutex_.lock();
      take_vehicle_state(/*realtime=*/true);
    }
    for (auto& h : io_.wheels) {
      h->drive.inverter.reset(WheelUnitState{});  // a just-started inverter: bridge off, zero currents
      h->drive.omega_last_rad_s = have_omega_ ? omega_[h->w] : 0.0;
      h->intake.have_cmd = false;
      h->drive.k = k0;
      publish(*h, WheelStepOutput{}, k0, wheel_health::kCommandStale);
      h->state_writer->flush();
    }
    spdlog::warn("joined the real-time run in progress at step {} ({}; wheel speed {} rad/s)", k0,
                 have_omega_ ? "speed from VehicleState" : "no VehicleState within 100 ms: speed 0",
                 have_omega_ ? omega_[io_.wheels.front()->w] : 0.0);
    shell_.publish(ev4wd_SERVICE_RUNNING, k0);
  }

  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<WheelShell*>(arg);
    std::lock_guard lock(self->mutex_);
    const bool realtime = !lockstep(self->o_);
    if (!realtime) {
      self->take_vehicle_state(false);
    }
    const int64_t now = now_ns();
    for (auto& h : self->io_.wheels) {
      ev4wd_WheelCommand c{};
      dds_sample_info_t info{};
      while (h->cmd_reader.take_one(c, &info) == 1) {
        h->intake.offer(c, h->from_allocator(info.publication_handle), h->w, h->drive.k, realtime, now, self->budget_,
                        self->log_);
      }
    }
    if (realtime) {
      return;
    }
    bool wrote = false;
    for (auto& h : self->io_.wheels) {
      if (h->intake.have_cmd && self->have_omega_ && self->omega_step_ == h->drive.k && h->drive.k < self->steps_) {
        self->integrate(*h, h->intake.cmd, self->omega_[h->w], 0);
        h->intake.have_cmd = false;
        ++h->drive.k;
        wrote = true;
      }
    }
    if (wrote) {
      self->io_.flush_states();
    }
  }

  // caller holds mutex_
  void take_vehicle_state(bool realtime) {
    take_valid(io_.vs_reader, log_, rejected_vs_, [&](const ev4wd_VehicleState& v) {
      for (std::size_t w = 0; w < kWheels; ++w) {
        omega_[w] = v.omega_rad_s[w];
      }
      omega_step_ = v.step;
      have_omega_ = true;
      if (!realtime && v.step > step_locked() && !joined_late_) {
        // A lockstep run reproduces ev4wd-sim from step 0 with every wheel: a wheel process that appears in a run
        // in progress (a restart) cannot take part. Said once, as a FAULT the launcher reports.
        joined_late_ = true;
        spdlog::error(
            "lockstep: this wheel process joined a run in progress (VehicleState at step {}, this wheel at step "
            "{}): a lockstep run needs every wheel from step 0 (run FAULT; only real time takes a restarted wheel "
            "back)",
            v.step, step_locked());
        shell_.publish(ev4wd_SERVICE_FAULT, step_locked(), 3);
      }
    });
  }

  // caller holds mutex_: exactly Simulation::step's wheel part (with no self-reported fault, which only the fault
  // signal sets: then the inverter does what its failure mode makes it do, control/inverter.hpp)
  void integrate(HostedWheel& h, const ev4wd_WheelCommand& c, double omega_rad_s, std::uint32_t extra_health) {
    host_.inject_fault(h.slot, WheelFaultSignal::process().fault(h.w));
    const WheelStepOutput o = host_.step(h.slot, to_component(c), omega_rad_s);
    publish(h, o, h.drive.k + 1, extra_health);
  }

  // caller holds mutex_: WheelState(step) = state at the start of `step`, with what step - 1 did
  void publish(HostedWheel& h, const WheelStepOutput& o, std::uint64_t step, std::uint32_t extra_health) {
    ev4wd_WheelState s = to_idl(h.drive.inverter.state(), o, host_.reported_limits(h.slot, o, step), h.w, step,
                                h.drive.omega_last_rad_s, cfg_.ts_s);
    s.health |= extra_health;
    s.loop_latency_us = h.intake.last_latency_us;
    s.deadline_misses = h.intake.deadline_misses;
    s.rejected_samples = h.intake.rejected + rejected_vs_;
    s.stamp_ns = now_ns();
    h.intake.last_state_stamp_ns = s.stamp_ns;
    write_logged(*h.state_writer, s, log_);
  }

  const ServiceOptions& o_;
  ServiceShell& shell_;
  SimConfig cfg_;
  std::uint64_t steps_;
  int timeout_periods_;
  rt::OwnStallTracker stall_;  ///< real time: this process's own stalls
  OwnStallLog stall_log_;
  dds::DataListener listener_;
  WheelHost host_;
  WheelEndpoints io_;
  mutable std::mutex mutex_;
  PerWheel<double> omega_{};
  std::uint64_t omega_step_ = 0;
  bool have_omega_ = false;
  std::uint32_t rejected_vs_ = 0;
  std::string stats_file_;
  bool joined_late_ = false;  ///< lockstep: this process appeared in a run in progress (a FAULT)
  RateLimitedLog log_;
  CommandBudget budget_;            ///< real time: the wheel's part of the loop budget (its commands' hops)
  rt::LatencyHistogram wake_late_;  ///< real time: tick due -> woken
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-wheel: one wheel's inverter proxy (PMSM circuit, FOC, safe state) as a DDS service"};
  ServiceOptions o;
  WheelOptions wo;
  add_common_options(app, o);
  add_wheel_options(app, wo);
  CLI11_PARSE(app, argc, argv);
  std::vector<std::size_t> wheels;
  try {
    wheels = WheelHost::parse(wo.wheels);
  } catch (const std::invalid_argument& e) {
    return app.exit(CLI::ValidationError("--wheel", e.what()));
  }
  const std::string name = WheelHost::name(wheels);
  const std::vector<std::uint16_t> indices = WheelHost::indices(wheels);
  WheelFaultSignal::install();
  return serve(name, o, [&] {
    ServiceShell shell(name, ev4wd_ROLE_WHEEL, indices, o);
    WheelShell unit(o, shell, wheels, wo.command_timeout_periods, wo.one_writer);
    unit.set_stats_file(wo.stats_file);
    unit.set_accepted_modes(command_mode_mask(wo.modes));
    spdlog::info("wheels {}, scenario {}, {} steps, mode {}, domain {}", wo.wheels, o.scenario, unit.steps(), o.mode,
                 o.domain_id);
    const RunOutcome run = run_steps(shell, unit, o);
    return finish_run(shell, run, unit.step(), unit.rejected(), unit.joined_late());
  });
}

// ev4wd-wheel --wheel fl|fr|rl|rr (or a list, e.g. fl,fr,rl,rr: several wheels hosted in one process, one writer
// and identity per wheel): the inverter proxy of one wheel as a DDS service. A thin shell over the wheel host
// (wheelhost/wheel_host.hpp: per wheel an inverter backend, control/inverter.hpp, the simulated PMSM drive behind
// a fault injector) and its wheels' DDS endpoints (wheelhost/hosted_wheel.hpp). Inputs: its own WheelCommand topic (ev4wd_WheelCommand_<wheel>) and VehicleState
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
#include <array>
#include <mutex>
#include <thread>

#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "wheelhost/fault_signal.hpp"
#include "wheelhost/hosted_wheel.hpp"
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
        ws_topic_(shell.participant(), shell.clock()),
        vs_topic_(shell.participant(), shell.clock()),
        vs_reader_(shell.participant(), vs_topic_),
        listener_(&WheelShell::on_data, this),
        host_(cfg_, wheels) {
    if (one_writer) {
      // One keyed writer for every hosted wheel: the states of a step travel in one packet per reader.
      shared_writer_ = dds::Writer<ev4wd_WheelState>(shell.participant(), ws_topic_,
                                                     recorded_writer_spec(dds::TopicKind::kWheelState, shell.clock()),
                                                     WheelHost::identity(wheels));
    }
    for (std::size_t i = 0; i < host_.size(); ++i) {
      auto& h = wheels_.emplace_back(std::make_unique<HostedWheel>(host_.drive(i), i, shell));
      if (one_writer) {
        h->state_writer = &shared_writer_;
      } else {
        h->own_writer = dds::Writer<ev4wd_WheelState>(shell.participant(), ws_topic_,
                                                      recorded_writer_spec(dds::TopicKind::kWheelState, shell.clock()),
                                                      wheel_identity(h->w));
      }
    }
    if (!lockstep(o_)) {
      for (auto& h : wheels_) {
        listener_.attach(h->cmd_reader);  // real time: commands are drained (and counted) from the start
      }
    }
  }

  [[nodiscard]] bool matched() const {
    if (vs_reader_.matched_writers() < 1) {
      return false;
    }
    for (const auto& h : wheels_) {
      if (h->cmd_reader.matched_writers() < 1 || h->state_writer->matched_peer_readers() < 2 + (o_.recorder ? 1 : 0)) {
        return false;
      }
    }
    return true;
  }
  [[nodiscard]] std::uint64_t step() const {
    std::lock_guard lock(mutex_);
    return step_locked();
  }
  /// Lockstep: what the next step still waits for (ServiceStatus.waiting_for).
  [[nodiscard]] std::uint32_t waiting() const {
    std::lock_guard lock(mutex_);
    const std::uint64_t k = step_locked();
    std::uint32_t m = 0;
    for (const auto& h : wheels_) {
      m |= h->drive.k == k && !h->have_cmd ? waiting::kWheelCommand : 0U;
    }
    m |= have_omega_ && omega_step_ >= k ? 0U : waiting::kVehicleState;
    return k >= steps_ ? 0U : m;
  }
  /// Discovery: what is not matched yet (start-up log).
  [[nodiscard]] std::string pending() const {
    std::string s;
    if (vs_reader_.matched_writers() < 1) {
      s += " VehicleState writer (plant);";
    }
    for (const auto& h : wheels_) {
      if (h->cmd_reader.matched_writers() < 1) {
        s += fmt::format(" {} writer (allocator);", wheel_command_topic_name(h->w));
      }
      const int need = 2 + (o_.recorder ? 1 : 0);
      if (h->state_writer->matched_peer_readers() < need) {
        s += fmt::format(" WheelState {} readers: {} of {} (allocator, plant{});", kWheelNames[h->w],
                         h->state_writer->matched_peer_readers(), need, o_.recorder ? ", recorder" : "");
      }
    }
    return s.empty() ? "nothing" : s;
  }
  // caller holds mutex_
  [[nodiscard]] std::uint64_t step_locked() const { return host_.next_step(steps_); }
  [[nodiscard]] bool done() const { return step() >= steps_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  /// Samples dropped as invalid (commands and vehicle states, all hosted wheels); read after the run.
  [[nodiscard]] std::uint64_t rejected() const {
    std::lock_guard lock(mutex_);
    std::uint64_t n = rejected_vs_;
    for (const auto& h : wheels_) {
      n += h->rejected;
    }
    return n;
  }

  void start_lockstep() {
    {
      std::lock_guard lock(mutex_);
      for (auto& h : wheels_) {
        publish(*h, WheelStepOutput{}, 0, 0);
        h->state_writer->flush();
      }
    }
    listener_.attach(vs_reader_);
    for (auto& h : wheels_) {
      listener_.attach(h->cmd_reader);
    }
    on_data(0, this);  // inputs that arrived before the listeners were attached
  }

  void stop_listening() {
    dds::DataListener::detach(vs_reader_);
    for (auto& h : wheels_) {
      dds::DataListener::detach(h->cmd_reader);
    }
  }

  void run_realtime(const ev4wd_RunControl& start, RealtimeReport& report) {
    report.add_hop("command_to_wheel", &budget_.command_to_wheel);
    report.add_hop("command_to_apply", &budget_.command_to_apply);
    report.add_hop("state_to_command", &budget_.state_to_command);
    report.add_hop("state_to_apply", &budget_.state_to_apply);
    report.add_hop("wake_late", &budget_.wake_late);
    report.set_own_stalls(&stall_);
    // Commands are taken by listener (attached at construction), so their arrival (and the loop latency) is seen
    // when it happens.
    const PeriodicTimer timer(start.stamp_ns, static_cast<int64_t>(std::llround(cfg_.ts_s * 1e9)),
                              static_cast<int64_t>(o_.phase_us * 1e3));
    const std::uint64_t k0 = std::min(timer.next_tick(now_ns()), steps_);
    if (k0 > 0) {
      rejoin(k0);
    }
    stall_ = rt::OwnStallTracker(own_stall_config(timer.period_ns()));
    std::uint64_t late_ticks = 0;
    for (std::uint64_t k = k0; k < steps_; ++k) {
      const int64_t late_ns = timer.sleep_until_tick(k);
      budget_.wake_late.add_ns(late_ns);
      if (late_ns > timer.period_ns()) {
        ++late_ticks;
      }
      if ((k & 127U) == 0 && shell_.stop_requested()) {
        break;
      }
      std::lock_guard lock(mutex_);
      take_vehicle_state(/*realtime=*/true);
      const int64_t now = now_ns();
      // A stall of this process is the allocator's to judge (a hung wheel): measured and reported here.
      if (stall_.tick(k, timer.due_ns(k), now)) {
        stall_log_.log(stall_.last(), "");
      }
      for (auto& h : wheels_) {
        if (k > k0 && (!h->have_cmd || h->cmd.state_stamp_ns != h->last_state_stamp_ns)) {
          ++h->deadline_misses;  // no command computed from our last state arrived within the period
        }
        const bool fresh = h->have_cmd && now - h->cmd_arrival_ns <= timeout_periods_ * timer.period_ns();
        std::uint32_t extra_health = 0;
        ev4wd_WheelCommand c = h->cmd;
        if (fresh && !h->cmd_applied) {
          // the loop budget's last stamp: this command is applied now (its first tick)
          budget_.command_to_apply.add_ns(now - h->cmd_arrival_ns);
          if (c.state_stamp_ns != 0) {
            budget_.state_to_apply.add_interval_ns(c.state_stamp_ns, now);
          }
        }
        h->cmd_applied = true;
        if (!fresh) {
          c.mode = ev4wd_MODE_SAFE;
          extra_health = wheel_health::kCommandStale;
          ++h->stale_steps;
        }
        h->drive.k = k;
        integrate(*h, c, omega_[h->w], extra_health);
        h->drive.k = k + 1;
      }
      for (auto& h : wheels_) {
        h->state_writer->flush();
      }
    }
    report.stop();
    detach_commands();
    for (const auto& h : wheels_) {
      const LatencyStats::Summary s = h->latency.summary();
      spdlog::info(
          "wheel {} real time: loop latency p50 {:.1f} us, p99 {:.1f} us, p99.9 {:.1f} us, max {:.1f} us "
          "over {} commands; deadline misses {} of {} steps ({:.3f} %); {} steps in safe state (stale)",
          kWheelNames[h->w], s.p50, s.p99, s.p999, s.max, s.n, h->deadline_misses, steps_,
          100.0 * h->deadline_misses / static_cast<double>(std::max<std::uint64_t>(steps_, 1)), h->stale_steps);
    }
    spdlog::info("real time: {} late ticks (> 1 period)", late_ticks);
    if (!stats_file_.empty()) {
      write_wheel_stats(stats_file_, wheels_, steps_);
    }
  }

  void set_stats_file(std::string f) { stats_file_ = std::move(f); }
  [[nodiscard]] bool joined_late() const {
    std::lock_guard lock(mutex_);
    return joined_late_;
  }
  /// Bit per ev4wd_CommandMode this wheel accepts; a command in another mode is dropped and counted.
  void set_accepted_modes(std::uint32_t mask) { accepted_modes_ = mask; }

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
    for (auto& h : wheels_) {
      h->drive.inverter.reset(WheelUnitState{});  // a just-started inverter: bridge off, zero currents
      h->drive.omega_last_rad_s = have_omega_ ? omega_[h->w] : 0.0;
      h->have_cmd = false;
      h->drive.k = k0;
      publish(*h, WheelStepOutput{}, k0, wheel_health::kCommandStale);
      h->state_writer->flush();
    }
    spdlog::warn("joined the real-time run in progress at step {} ({}; wheel speed {} rad/s)", k0,
                 have_omega_ ? "speed from VehicleState" : "no VehicleState within 100 ms: speed 0",
                 have_omega_ ? omega_[wheels_.front()->w] : 0.0);
    shell_.publish(ev4wd_SERVICE_RUNNING, k0);
  }

  void detach_commands() {
    for (auto& h : wheels_) {
      dds::DataListener::detach(h->cmd_reader);
    }
  }

  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<WheelShell*>(arg);
    std::lock_guard lock(self->mutex_);
    const bool realtime = !lockstep(self->o_);
    if (!realtime) {
      self->take_vehicle_state(false);
    }
    const int64_t now = now_ns();
    for (auto& h : self->wheels_) {
      ev4wd_WheelCommand c{};
      dds_sample_info_t info{};
      while (h->cmd_reader.take_one(c, &info) == 1) {
        ++h->taken;
        if (!h->from_allocator(info.publication_handle)) {
          ++h->foreign;
          ++h->rejected;
          self->log_.warn("WheelCommand for {} step {} dropped: not from the allocator (an unknown writer)",
                          kWheelNames[h->w], c.step);
          continue;
        }
        const bool mode_accepted = c.mode >= 0 && c.mode < 3 && ((self->accepted_modes_ >> c.mode) & 1U) != 0;
        if (!valid(c) || c.wheel != h->w || !mode_accepted) {
          ++h->rejected;
          self->log_.warn("WheelCommand for {} step {} dropped: non-finite field, wrong wheel ({}) or bad mode ({})",
                          kWheelNames[h->w], c.step, c.wheel, static_cast<int>(c.mode));
          continue;
        }
        if (realtime) {
          h->overwritten += h->have_cmd && !h->cmd_applied ? 1U : 0U;
          h->cmd = c;
          h->have_cmd = true;
          h->cmd_applied = false;
          h->cmd_arrival_ns = now;
          self->budget_.command_to_wheel.add_interval_ns(c.stamp_ns, now);
          if (c.state_stamp_ns != 0) {
            self->budget_.state_to_command.add_interval_ns(c.state_stamp_ns, now);  // every command, however late
          }
          // A command computed from this wheel's last state (a stamp of 0: none yet, e.g. a command sent before the
          // first state, which would otherwise match the initial 0 and count the uptime as a latency).
          if (c.state_stamp_ns != 0 && c.state_stamp_ns == h->last_state_stamp_ns) {
            h->last_latency_us = static_cast<double>(now - c.state_stamp_ns) * 1e-3;
            h->latency.add(h->last_latency_us);
          }
        } else if (c.step == h->drive.k) {
          h->cmd = c;
          h->have_cmd = true;
        } else {
          self->log_.warn("WheelCommand for {} step {} ignored (expecting {})", kWheelNames[h->w], c.step, h->drive.k);
        }
      }
    }
    if (realtime) {
      return;
    }
    bool wrote = false;
    for (auto& h : self->wheels_) {
      if (h->have_cmd && self->have_omega_ && self->omega_step_ == h->drive.k && h->drive.k < self->steps_) {
        self->integrate(*h, h->cmd, self->omega_[h->w], 0);
        h->have_cmd = false;
        ++h->drive.k;
        wrote = true;
      }
    }
    if (wrote) {
      for (auto& h : self->wheels_) {
        h->state_writer->flush();
      }
    }
  }

  // caller holds mutex_
  void take_vehicle_state(bool realtime) {
    ev4wd_VehicleState v{};
    while (vs_reader_.take_one(v) == 1) {
      if (!valid(v)) {
        ++rejected_vs_;
        log_.warn("VehicleState step {} dropped: non-finite field", v.step);
        continue;
      }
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
    }
  }

  // caller holds mutex_: exactly Simulation::step's wheel part (with no self-reported fault, which only the fault
  // signal sets: then the inverter does what its failure mode makes it do, control/inverter.hpp)
  void integrate(HostedWheel& h, const ev4wd_WheelCommand& c, double omega_rad_s, std::uint32_t extra_health) {
    FaultInjector& inverter = h.drive.inverter;
    if (inverter.inject(WheelFaultSignal::process().fault(h.w))) {
      const WheelFault& f = inverter.fault();
      spdlog::warn("wheel {}: self-reported fault {} (fraction {:.2f}) from step {}{}", kWheelNames[h.w],
                   static_cast<int>(f.kind), f.fraction, h.drive.k,
                   f.kind == WheelFaultKind::kTorqueStuck
                       ? fmt::format(", torque stuck at {:.3f} N m", inverter.stuck_torque_nm())
                       : std::string());
    }
    const WheelStepOutput o = host_.step(h.slot, to_component(c), omega_rad_s);
    publish(h, o, h.drive.k + 1, extra_health);
  }

  // caller holds mutex_: WheelState(step) = state at the start of `step`, with what step - 1 did
  void publish(HostedWheel& h, const WheelStepOutput& o, std::uint64_t step, std::uint32_t extra_health) {
    ev4wd_WheelState s = to_idl(h.drive.inverter.state(), o, host_.reported_limits(h.slot, o, step), h.w, step,
                                h.drive.omega_last_rad_s, cfg_.ts_s);
    s.health |= extra_health;
    s.loop_latency_us = h.last_latency_us;
    s.deadline_misses = h.deadline_misses;
    s.rejected_samples = h.rejected + rejected_vs_;
    s.stamp_ns = now_ns();
    h.last_state_stamp_ns = s.stamp_ns;
    const dds_return_t rc = h.state_writer->write(s);
    if (rc < 0) {
      log_.warn("WheelState write failed: {}", dds::retcode_name(rc));
    }
  }

  const ServiceOptions& o_;
  ServiceShell& shell_;
  SimConfig cfg_;
  std::uint64_t steps_;
  int timeout_periods_;
  rt::OwnStallTracker stall_;  ///< real time: this process's own stalls
  OwnStallLog stall_log_;
  dds::Topic<ev4wd_WheelState> ws_topic_;
  dds::Topic<ev4wd_VehicleState> vs_topic_;
  dds::Reader<ev4wd_VehicleState> vs_reader_;
  dds::DataListener listener_;
  dds::Writer<ev4wd_WheelState> shared_writer_;
  WheelHost host_;
  std::vector<std::unique_ptr<HostedWheel>> wheels_;
  mutable std::mutex mutex_;
  PerWheel<double> omega_{};
  std::uint64_t omega_step_ = 0;
  bool have_omega_ = false;
  std::uint32_t rejected_vs_ = 0;
  std::string stats_file_;
  std::uint32_t accepted_modes_ = 0x7U;
  bool joined_late_ = false;  ///< lockstep: this process appeared in a run in progress (a FAULT)
  RateLimitedLog log_;
  /// Real time: the wheel's part of the loop budget (docs/summary-json.md, realtime.loop_budget), every hosted
  /// wheel in one histogram per hop. Stamps: the WheelState's stamp_ns (written), the WheelCommand's stamp_ns
  /// (written by the allocator) and state_stamp_ns (the state it was computed from), its arrival here (taken by
  /// the listener) and the tick that applies it; CLOCK_MONOTONIC in every process.
  struct Budget {
    rt::LatencyHistogram command_to_wheel;  ///< WheelCommand written -> taken here
    rt::LatencyHistogram command_to_apply;  ///< taken -> applied by a tick
    rt::LatencyHistogram state_to_command;  ///< WheelState written -> the command computed from it taken here
    rt::LatencyHistogram state_to_apply;    ///< WheelState written -> that command applied
    rt::LatencyHistogram wake_late;         ///< tick due -> woken
  } budget_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-wheel: one wheel's inverter proxy (PMSM circuit, FOC, safe state) as a DDS service"};
  ServiceOptions o;
  std::string wheel_list;
  int timeout_periods = 5;
  std::string stats_file;
  bool one_writer = false;
  std::vector<std::string> modes{"torque", "voltage", "safe"};
  add_common_options(app, o);
  app.add_option("--command-modes", modes, "command modes this inverter accepts (others are dropped and counted)")
      ->check(CLI::IsMember({"torque", "voltage", "safe"}))
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--wheel", wheel_list, "fl, fr, rl or rr; a comma list hosts several wheels in this process")
      ->required();
  app.add_option("--command-timeout", timeout_periods,
                 "real time: control periods without a fresh command before the safe ramp to zero torque")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--one-writer", one_writer,
               "hosted wheels: one keyed WheelState writer (identity wheel=fl,fr,...) instead of one per wheel");
  app.add_option("--stats-file", stats_file, "real time: write latency and deadline statistics (JSON) at exit");
  CLI11_PARSE(app, argc, argv);
  std::vector<std::size_t> wheels;
  try {
    wheels = WheelHost::parse(wheel_list);
  } catch (const std::invalid_argument& e) {
    return app.exit(CLI::ValidationError("--wheel", e.what()));
  }
  const std::string name = WheelHost::name(wheels);
  const std::vector<std::uint16_t> indices = WheelHost::indices(wheels);
  WheelFaultSignal::install();
  return serve(name, o, [&] {
    ServiceShell shell(name, ev4wd_ROLE_WHEEL, indices, o);
    WheelShell unit(o, shell, wheels, timeout_periods, one_writer);
    unit.set_stats_file(stats_file);
    std::uint32_t mask = 0;
    for (const auto& m : modes) {
      mask |=
          m == "torque" ? 1U << ev4wd_MODE_TORQUE : (m == "voltage" ? 1U << ev4wd_MODE_VOLTAGE : 1U << ev4wd_MODE_SAFE);
    }
    unit.set_accepted_modes(mask);
    spdlog::info("wheels {}, scenario {}, {} steps, mode {}, domain {}", wheel_list, o.scenario, unit.steps(), o.mode,
                 o.domain_id);
    const RunOutcome run = run_steps(shell, unit, o);
    return finish_run(shell, run, unit.step(), unit.rejected(), unit.joined_late());
  });
}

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
//           then allocates over the wheels that are alive (WriterMonitor) and fresh (Staleness).
#include <array>
#include <bit>
#include <mutex>

#include "alloc/strategy.hpp"
#include "control/wheel_fault.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "sim/summary.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

constexpr std::uint64_t kTelemetryBatch = 16;

ev4wd_CommandMode to_idl(WheelMode m) {
  switch (m) {
    case WheelMode::kTorque:
      return ev4wd_MODE_TORQUE;
    case WheelMode::kVoltage:
      return ev4wd_MODE_VOLTAGE;
    case WheelMode::kSafe:
      break;
  }
  return ev4wd_MODE_SAFE;
}

/// Real time: per wheel, when its liveliness was lost (WriterMonitor: the process is gone or hung, ~one 50 ms
/// lease after the fact) and when it was left out of the allocation (not alive, or no fresh WheelState for 5
/// periods: usually a few ms after the fact; not when every live wheel is stale at once, which is a stall of this
/// process or the machine: then the previous set is kept); how many ticks allocated over 4, 3, ... wheels. Fixed size
/// in the loop (a log line on a liveliness change only); JSON at the end.
class WheelLossLog {
 public:
  void tick(std::uint64_t k, int64_t now, std::uint32_t live, std::uint32_t allocated) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      const std::uint32_t bit = 1U << w;
      Wheel& x = wheels_[w];
      if ((prev_live_ & bit) != 0 && (live & bit) == 0) {
        ++x.losses;
        x.lost_step = k;
        x.lost_ns = now;
        if (x.n_loss_events < x.loss_events.size()) {
          x.loss_events[x.n_loss_events++] = Stamp{k, now};
        }
        if (own_stall_over_) {
          spdlog::warn(
              "wheel {} lost at step {} (WheelState writer's liveliness expired, and still not back {} ticks after "
              "this process's own stall): allocating over {}",
              kWheelNames[w], k, own_stall_over_ticks_, wheel_list(allocated));
        } else {
          spdlog::warn("wheel {} lost at step {} (WheelState writer's liveliness expired): allocating over {}",
                       kWheelNames[w], k, wheel_list(allocated));
        }
      } else if ((prev_live_ & bit) == 0 && (live & bit) != 0) {
        spdlog::warn("wheel {} alive again at step {}", kWheelNames[w], k);
      }
      if ((prev_allocated_ & bit) != 0 && (allocated & bit) == 0) {
        ++x.exclusions;
        x.excluded_since_step = k;
        x.excluded_since_ns = now;
        if (x.n_exclusion_events < x.exclusion_events.size()) {
          x.exclusion_events[x.n_exclusion_events++] = Stamp{k, now};
        }
      }
      x.ticks_excluded += (allocated & bit) == 0 ? 1U : 0U;
    }
    ++ticks_by_count_[static_cast<std::size_t>(std::popcount(allocated & 0xFU))];
    prev_live_ = live;
    prev_allocated_ = allocated;
    own_stall_over_ = false;
    ++ticks_;
  }

  /// Wheel w was taken back into the allocation at step k (after a loss or an exclusion: a restarted wheel).
  void readmitted(std::size_t w, std::uint64_t k, int64_t now) {
    Wheel& x = wheels_[w];
    ++x.readmissions;
    if (x.n_events < x.events.size()) {
      x.events[x.n_events++] = Event{x.excluded_since_step, x.excluded_since_ns, k, now};
    }
    spdlog::warn("wheel {} taken back into the allocation at step {} (excluded since step {}): ramping its share",
                 kWheelNames[w], k, x.excluded_since_step);
  }

  /// The first tick after a stall of this process (rt::OwnStallTracker): said in the log, with its steps.
  void own_stall_began(const rt::OwnStall& s) {
    own_kept_ = 0;
    own_logged_ = own_log_.log(s,
                               "; what its wheels' liveliness and states did inside it is its own: the wheels "
                               "allocated before it stay allocated unless still lost after it");
  }
  /// Every tick: `kept`, the wheels allocated only because their lapse is this process's own; at the end of the
  /// recovery of a stall that was logged, which wheels that was (the liveliness losses after it: tick()).
  void own_stall_tick(std::uint64_t k, bool recovering, std::uint32_t kept, const rt::OwnStall& s) {
    own_kept_ |= kept;
    for (std::size_t w = 0; w < kWheels; ++w) {
      own_kept_ticks_[w] += ((kept >> w) & 1U) != 0 ? 1U : 0U;
    }
    if (was_recovering_ && !recovering && own_logged_) {
      spdlog::warn(
          "own stall over at step {} (caught up at step {}, {:.1f} ms after it resumed): wheels whose liveliness or "
          "states lapsed inside it, kept allocated: {}",
          k, s.caught_up_step, static_cast<double>(s.caught_up_ns - s.end_ns) * 1e-6, wheel_list(own_kept_));
      own_stall_over_ = true;
      own_stall_over_ticks_ = k - s.step_resumed;
    }
    was_recovering_ = recovering;
  }

  /// A tick in which every live wheel was stale at once (a stall of this process or the machine): the previous
  /// tick's wheel set was kept.
  void stalled() { ++stall_ticks_; }
  [[nodiscard]] std::uint64_t stall_ticks() const { return stall_ticks_; }

  [[nodiscard]] nlohmann::json json() const {
    nlohmann::json j;
    j["ticks"] = ticks_;
    j["stall_ticks"] = stall_ticks_;
    for (std::size_t n = 0; n <= kWheels; ++n) {
      j["ticks_by_wheels_allocated"][std::to_string(n)] = ticks_by_count_[n];
    }
    for (std::size_t w = 0; w < kWheels; ++w) {
      const Wheel& x = wheels_[w];
      const std::uint32_t bit = 1U << w;
      nlohmann::json e = {{"liveliness_losses", x.losses},
                          {"alive_at_end", (prev_live_ & bit) != 0},
                          {"exclusions", x.exclusions},
                          {"ticks_excluded", x.ticks_excluded},
                          {"allocated_at_end", (prev_allocated_ & bit) != 0},
                          {"own_stall_ticks_kept", own_kept_ticks_[w]}};
      if (x.losses > 0) {
        e["lost_step"] = x.lost_step;
        e["lost_stamp_ns"] = x.lost_ns;
      }
      if (x.exclusions > 0) {
        e["excluded_since_step"] = x.excluded_since_step;
        e["excluded_since_stamp_ns"] = x.excluded_since_ns;
      }
      e["readmissions"] = x.readmissions;
      e["rejoins"] = nlohmann::json::array();
      for (std::size_t i = 0; i < x.n_events; ++i) {
        const Event& v = x.events[i];
        e["rejoins"].push_back({{"excluded_step", v.excluded_step},
                                {"excluded_stamp_ns", v.excluded_ns},
                                {"readmitted_step", v.readmitted_step},
                                {"readmitted_stamp_ns", v.readmitted_ns}});
      }
      // every loss and exclusion (the first kEvents of each), for fault campaigns (ev4wd-chaos report)
      e["loss_events"] = nlohmann::json::array();
      for (std::size_t i = 0; i < x.n_loss_events; ++i) {
        e["loss_events"].push_back({{"step", x.loss_events[i].step}, {"stamp_ns", x.loss_events[i].ns}});
      }
      e["exclusion_events"] = nlohmann::json::array();
      for (std::size_t i = 0; i < x.n_exclusion_events; ++i) {
        e["exclusion_events"].push_back({{"step", x.exclusion_events[i].step}, {"stamp_ns", x.exclusion_events[i].ns}});
      }
      j["wheels"][std::string(kWheelNames[w])] = e;
    }
    return j;
  }

 private:
  struct Event {
    std::uint64_t excluded_step = 0;
    int64_t excluded_ns = 0;
    std::uint64_t readmitted_step = 0;
    int64_t readmitted_ns = 0;
  };
  struct Stamp {
    std::uint64_t step = 0;
    int64_t ns = 0;
  };
  static constexpr std::size_t kEvents = 512;
  struct Wheel {
    std::array<Stamp, kEvents> loss_events{};  // fixed size: recorded in the loop
    std::size_t n_loss_events = 0;
    std::array<Stamp, kEvents> exclusion_events{};
    std::size_t n_exclusion_events = 0;
    std::uint64_t readmissions = 0;
    std::array<Event, kEvents> events{};  // the first kEvents rejoins (fixed size: recorded in the loop)
    std::size_t n_events = 0;
    std::uint64_t losses = 0;
    std::uint64_t lost_step = 0;  // the last loss
    int64_t lost_ns = 0;
    std::uint64_t exclusions = 0;
    std::uint64_t excluded_since_step = 0;  // the start of the last exclusion
    int64_t excluded_since_ns = 0;
    std::uint64_t ticks_excluded = 0;
  };
  PerWheel<Wheel> wheels_{};
  std::uint64_t stall_ticks_ = 0;
  std::uint32_t own_kept_ = 0;  ///< wheels kept through the present (or last) own stall
  bool was_recovering_ = false;
  bool own_logged_ = false;
  OwnStallLog own_log_;
  bool own_stall_over_ = false;  ///< this tick ended a recovery (a loss now is a wheel lost inside the stall)
  std::uint64_t own_stall_over_ticks_ = 0;
  PerWheel<std::uint64_t> own_kept_ticks_{};
  std::array<std::uint64_t, kWheels + 1> ticks_by_count_{};
  std::uint32_t prev_live_ = 0xFU;  // the run starts with every wheel alive (the start barrier)
  std::uint32_t prev_allocated_ = 0xFU;
  std::uint64_t ticks_ = 0;
};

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
    write_json_file(path, losses_.json());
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
        losses_.own_stall_began(stall_.last());
      }
      // After a stall of this process (its Cyclone threads included), the leases it watches expired and its inputs
      // went stale in its own view: the wheels alive before the stall stay so while it catches up and for a grace
      // after it (rt::OwnStallTracker); a wheel that really died in it is left out when stale and lost once the grace
      // is over.
      // Freshness is judged on this process's running time (the gap not counted): a wheel that died inside the
      // stall is stale 5 periods after it, as without one; a live one has sent states that are taken at once.
      const bool recovering = stall_.recovering(now);
      const std::uint32_t seen_fresh = staleness_.fresh_mask_by_time(now, 5 * timer.period_ns());
      std::uint32_t fresh = 0;
      for (std::size_t w = 0; w < kWheels; ++w) {
        const bool f = staleness_.seen(w) && stall_.running_age_ns(staleness_.last_ns(w), now) <= 5 * timer.period_ns();
        fresh |= f ? (1U << w) : 0U;
      }
      const std::uint32_t live = own_live_.filter(seen_live, recovering);
      std::uint32_t alive = live & fresh;
      losses_.own_stall_tick(k, recovering, alive & ~(seen_live & seen_fresh), stall_.last());
      if (alive == 0 && live != 0) {
        // Every live wheel stale at once: this process (or the whole machine) stalled, not four wheels. Keep the
        // last set allocated over (its live members) rather than command zero torque everywhere; counted.
        alive = live & last_alive_;
        losses_.stalled();
      }
      last_alive_ = alive;
      // Self-reported drive faults (wheel_health, control/wheel_fault.hpp): a wheel without torque is left out
      // like a lost one; a stuck one is not allocated but given to the strategy as a known disturbance. Both
      // must pass the rejoin rule once the fault clears.
      std::uint32_t lost = 0;
      std::uint32_t stuck = 0;
      for (std::size_t w = 0; w < kWheels; ++w) {
        lost |= (ws_[w].health & wheel_health::kTorqueLost) != 0 ? (1U << w) : 0U;
        stuck |= (ws_[w].health & wheel_health::kTorqueStuck) != 0 ? (1U << w) : 0U;
      }
      const std::uint32_t usable = alive;
      alive = admit(k, now, alive & ~lost & ~stuck, live, lost | stuck);
      stuck &= usable;
      losses_.tick(k, now, live, alive);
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
        incomplete, input_wait_us_, losses_.stall_ticks());
  }

 private:
  // caller holds mutex_. Real time: which of the usable wheels (`usable`: alive and fresh) the allocation may use.
  // A wheel that dropped out is taken back only after kRejoinStates consecutive fresh states without an unhealthy
  // bit (a restarted process starts in safe state, with the run's step: services/wheel),
  // and then with its torque limits ramped over kRejoinRampTicks, so that its share grows smoothly.
  // A live wheel that was only late for a few ticks (stale states on a loaded machine) is taken back at once: the
  // rejoin rule applies to a wheel whose liveliness was lost (its process died, hung or was restarted: a new
  // process needs far longer than the 50 ms lease to start and be discovered).
  std::uint32_t admit(std::uint64_t k, int64_t now, std::uint32_t usable, std::uint32_t live, std::uint32_t faulted) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      const std::uint32_t bit = 1U << w;
      if ((live & bit) == 0 || (faulted & bit) != 0) {
        rejoining_ |= bit;
      }
      if ((usable & bit) == 0) {
        admitted_ &= ~bit;
        good_states_[w] = 0;
      } else if ((admitted_ & bit) == 0 && (rejoining_ & bit) == 0) {
        admitted_ |= bit;  // back from a short staleness: no ramp
      } else if ((admitted_ & bit) == 0) {
        // N distinct states, each healthy, while the wheel stays usable (fresh within 5 periods); on a loaded
        // machine a tick may pass without a new state: it neither counts nor resets
        if (ws_[w].step != counted_step_[w]) {
          counted_step_[w] = ws_[w].step;
          good_states_[w] = (ws_[w].health & kUnhealthy) == 0 ? good_states_[w] + 1 : 0;
        }
        if (good_states_[w] >= kRejoinStates) {
          admitted_ |= bit;
          rejoining_ &= ~bit;
          ramping_[w] = true;
          ramp_start_[w] = k;
          losses_.readmitted(w, k, now);
        }
      }
      ramping_[w] = ramping_[w] && (admitted_ & bit) != 0 && k - ramp_start_[w] + 1 < kRejoinRampTicks;
      ramp_[w] =
          !ramping_[w] ? 1.0 : static_cast<double>(k - ramp_start_[w] + 1) / static_cast<double>(kRejoinRampTicks);
    }
    return usable & admitted_;
  }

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
      ev4wd_WheelCommand c{};
      c.wheel = static_cast<std::uint16_t>(w);
      c.step = k_;
      c.stamp_ns = stamp;
      c.mode = to_idl(a.commands[w].mode);
      c.torque_nm = a.commands[w].torque_nm;
      c.u_d_v = a.commands[w].u_d_v;
      c.u_q_v = a.commands[w].u_q_v;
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
    ev4wd_AllocatorStatus st{};
    st.step = k_;
    st.stamp_ns = stamp;
    st.status = a.status;
    st.solve_time_us = a.solve_time_us;
    st.iterations = static_cast<std::uint32_t>(a.iterations);
    st.fx_unallocated_n = a.fx_unallocated_n;
    st.mz_unallocated_nm = a.mz_unallocated_nm;
    st.wheels_alive_mask = static_cast<std::uint16_t>(alive);
    st.rejected_inputs = static_cast<std::uint32_t>(rejected_);
    st.deadline_misses = static_cast<std::uint32_t>(deadline_misses_) + wheel_misses;
    st.loop_latency_us = latency_us;
    for (std::size_t w = 0; w < kWheels; ++w) {
      st.torque_planned_nm[w] = a.torque_planned_nm[w];
    }
    st.solved = a.solved;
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
  std::uint32_t last_alive_ = 0;  ///< real time: the wheel set of the previous tick
  dds::Reader<ev4wd_VehicleState> vs_reader_;
  dds::Reader<ev4wd_MotionDemand> md_reader_;
  dds::Reader<ev4wd_WheelState> ws_reader_;
  dds::WheelWriters ws_writers_;  ///< a wheel's state counts only from a writer in that wheel's partition
  dds::DataListener listener_;
  mutable std::mutex mutex_;
  bool started_ = false;
  dds::WriterMonitor monitor_;
  WheelLiveliness liveliness_;
  WheelLossLog losses_;
  rt::OwnStallTracker stall_;  ///< real time: this process's own stalls
  rt::OwnLapses own_live_;     ///< the wheels' liveliness, with the lapses inside an own stall put back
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
  /// Real time, taking a wheel back (a restarted wheel process): after kRejoinStates consecutive fresh, healthy
  /// states, its torque limits given to the strategy ramp from 0 to full over kRejoinRampTicks.
  static constexpr int kRejoinStates = 20;
  static constexpr std::uint64_t kRejoinRampTicks = 100;
  static constexpr std::uint32_t kUnhealthy = wheel_health::kCommandStale | wheel_health::kCommandRejected |
                                              wheel_health::kOverCurrent | wheel_health::kTorqueLost |
                                              wheel_health::kTorqueStuck;
  std::uint32_t admitted_ = 0xFU;  ///< wheels the allocation may use (every wheel at the start barrier)
  std::uint32_t rejoining_ = 0;    ///< wheels that must pass the rejoin rule before they are used again
  PerWheel<int> good_states_{};
  PerWheel<std::uint64_t> counted_step_{};
  PerWheel<std::uint64_t> ramp_start_{};
  PerWheel<bool> ramping_{};
  PerWheel<double> ramp_{1.0, 1.0, 1.0, 1.0};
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

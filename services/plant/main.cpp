// ev4wd-plant: the vehicle (chassis, tires, wheel spin, load transfer, resistances) as a DDS service.
// A thin shell over VehiclePlant (model/vehicle.hpp): inputs are the wheels' mean torques (WheelState) and the
// steering (MotionDemand); outputs are VehicleState (state at the start of step k, with the vertical loads the
// allocator uses) and PlantStep (what step k did: tire forces, energies; for the recorder).
//
// lockstep: publish VehicleState(0) on RUN_START; once MotionDemand(k) and the four WheelState(k + 1) (the
//           torques of step k) are in, step, publish PlantStep(k) and VehicleState(k + 1). Woken by listener.
// realtime: on its own 1 kHz timer, step with the latest torques and steering; a wheel whose WheelState writer is
//           not alive (process killed or hung: liveliness) gives zero torque.
// A received torque beyond the drive's limits at that wheel's speed (same drive model, small tolerance:
// check_wheel_torque) is clamped to the limit, counted per wheel and logged; the counts close the run's log.
#include <mutex>
#include <optional>
#include <vector>

#include "runtime/intake.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"
#include "runtime/ticks.hpp"
#include "sim/stages.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

constexpr std::uint64_t kTelemetryBatch = 16;

class PlantShell {
 public:
  PlantShell(const ServiceOptions& o, ServiceShell& shell)
      : o_(o),
        shell_(shell),
        cfg_(make_sim_config(o)),
        plant_(cfg_.vehicle),
        steps_(steps_total(cfg_)),
        state_(plant_.rolling_state(cfg_.maneuver.initial_speed_m_s)),
        kinetic_start_j_(plant_.kinetic_energy_j(state_)),
        vs_topic_(shell.participant(), shell.clock()),
        md_topic_(shell.participant(), shell.clock()),
        ws_topic_(shell.participant(), shell.clock()),
        ps_topic_(shell.participant(), shell.clock()),
        vs_writer_(shell.participant(), vs_topic_, recorded_writer_spec(dds::TopicKind::kVehicleState, shell.clock()),
                   "plant"),
        ps_writer_(shell.participant(), ps_topic_, recorded_writer_spec(dds::TopicKind::kPlantStep, shell.clock()),
                   "plant"),
        md_reader_(shell.participant(), md_topic_),
        ws_reader_(shell.participant(), ws_topic_),
        ws_writers_(ws_reader_),
        listener_(&PlantShell::on_data, this) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      drives_.emplace_back(cfg_.vehicle.drives[w].motor, cfg_.vehicle.drives[w].inverter);
    }
    if (!lockstep(o)) {
      // Real time only (lockstep wakes on ws_reader_ by listener, and a reader has one listener).
      monitor_.emplace(ws_reader_);
      liveliness_.emplace(*monitor_);
    }
  }

  [[nodiscard]] bool matched() const {
    const int readers_of_state = 2 + o_.wheel_processes + (o_.recorder ? 1 : 0);
    return vs_writer_.matched_peer_readers() >= readers_of_state &&
           ps_writer_.matched_peer_readers() >= (o_.recorder ? 1 : 0) && md_reader_.matched_writers() >= 1 &&
           ws_reader_.matched_writers() >= o_.wheel_writers;  // matched endpoints only: leases flap under load
  }

  [[nodiscard]] bool done() const {
    std::lock_guard lock(mutex_);
    return k_ >= steps_;
  }
  [[nodiscard]] std::uint64_t step() const {
    std::lock_guard lock(mutex_);
    return k_;
  }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }
  [[nodiscard]] bool fault() const { return fault_; }
  /// Lockstep: the inputs of step k not yet in (ServiceStatus.waiting_for).
  [[nodiscard]] std::uint32_t waiting() const {
    std::lock_guard lock(mutex_);
    if (k_ >= steps_) {
      return 0;
    }
    std::uint32_t m = have_demand_ ? 0U : waiting::kMotionDemand;
    for (std::size_t w = 0; w < kWheels; ++w) {
      m |= ((have_torque_ >> w) & 1U) != 0 ? 0U : (waiting::kWheelState0 << w);
    }
    return m;
  }

  void report_torque_checks() const {
    std::lock_guard lock(mutex_);
    const std::uint64_t total = torque_clamped_[0] + torque_clamped_[1] + torque_clamped_[2] + torque_clamped_[3];
    const auto log = total > 0 ? spdlog::level::warn : spdlog::level::info;
    spdlog::log(log, "wheel torques clamped to the drive's limits (steps): fl {}, fr {}, rl {}, rr {}",
                torque_clamped_[0], torque_clamped_[1], torque_clamped_[2], torque_clamped_[3]);
  }

  void start_lockstep() {
    {
      std::lock_guard lock(mutex_);
      publish_state();
    }
    listener_.attach(md_reader_);
    listener_.attach(ws_reader_);
    on_data(0, this);  // inputs that arrived before the listeners were attached
  }

  void stop_listening() {
    dds::DataListener::detach(md_reader_);
    dds::DataListener::detach(ws_reader_);
  }

  void run_realtime(const ev4wd_RunControl& start, RealtimeReport& report) {
    report.add_hop("wake_late", &wake_late_);
    report.set_own_stalls(&stall_);
    LoopTicks ticks(start, cfg_.ts_s, o_, wake_late_);
    const PeriodicTimer& timer = ticks.timer();
    period_ns_ = timer.period_ns();
    stall_ = rt::OwnStallTracker(own_stall_config(period_ns_));
    if (timer.next_tick(now_ns()) > 0) {
      // The plant is the vehicle: a plant process that starts in a run in progress has lost the vehicle's state.
      spdlog::error("real time: the plant cannot join a run in progress (step {}): the vehicle's state is lost",
                    timer.next_tick(now_ns()));
      fault_ = true;
      return;
    }
    {
      std::lock_guard lock(mutex_);
      publish_state();
    }
    for (std::uint64_t k = 0; k < steps_; ++k) {
      ticks.sleep_until(k);
      if (stop_due(k, shell_)) {
        break;
      }
      std::lock_guard lock(mutex_);
      take_inputs(/*realtime=*/true);
      drop_lost_wheels(k, timer.due_ns(k));
      advance();
    }
    report.stop();
    spdlog::info("real time: {} steps, {} late ticks (> 1 period); {} wheel-steps at zero torque (wheel lost)", step(),
                 ticks.late_ticks(), lost_wheel_steps_);
  }

 private:
  static void on_data(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<PlantShell*>(arg);
    std::lock_guard lock(self->mutex_);
    self->take_inputs(/*realtime=*/false);
    while (self->k_ < self->steps_ && self->have_demand_ && self->have_torque_ == 0xFU) {
      self->advance();
    }
  }

  // caller holds mutex_
  void take_inputs(bool realtime) {
    take_valid(md_reader_, log_, rejected_, [&](const ev4wd_MotionDemand& d) {
      if (realtime || d.step == k_) {
        steer_rad_ = d.steer_rad;
        have_demand_ = true;
      }
    });
    take_valid_states(ws_reader_, ws_writers_, log_, rejected_, [&](const ev4wd_WheelState& s) {
      if (realtime || s.step == k_ + 1) {  // the state after step k carries the mean torque of step k
        torque_nm_[s.wheel] = s.torque_nm;
        have_torque_ |= 1U << s.wheel;
        state_rx_ns_[s.wheel] = now_ns();
      }
    });
  }

  // caller holds mutex_. Real time: a wheel whose WheelState writer lost its liveliness (process killed or hung,
  // ~one 50 ms lease after the fact), or that sent no state for kSilentPeriods (20 ms: a dead inverter's bridge is
  // open long before its lease expires; 10 ms also cut live wheels' torque on a loaded machine), gives no torque: its
  // inverter is off, the wheel rolls free. A late state holds the last torque (latest-sample semantics); every wheel
  // silent at once is this process's stall, not four dead inverters (the torques are held). Holding a killed wheel's
  // torque until its lease expired gave the vehicle ~50 ms of torque that no inverter produced per kill (the record's
  // energy balance showed it). A stall of this process (rt::OwnStallTracker) is not its wheels': the wheels driving
  // before it keep their torque while it catches up and for a grace after it; one still lost after that is lost.
  void drop_lost_wheels(std::uint64_t k, int64_t due_ns) {
    std::uint32_t live = liveliness_->mask();  // read before the clock: a stop between the two is a gap of this tick
    const int64_t now = now_ns();
    if (stall_.tick(k, due_ns, now)) {
      stall_log_.log(stall_.last(),
                     "; the wheels' liveliness and silence inside it are its own: their torques are kept unless they "
                     "are still lost after it");
    }
    live = stall_.mask_own_lapses(live, now);  // the lease lapses inside the stall put back
    // on this process's running time: the stall's gap is not a wheel's silence
    const std::uint32_t silent = stall_.freshness(state_rx_ns_, now, kSilentPeriods * period_ns_).stale();
    if ((silent & live) != live) {
      live &= ~silent;
    }
    for (std::size_t w = 0; w < kWheels; ++w) {
      const std::uint32_t bit = 1U << w;
      if ((live_ & bit) != 0 && (live & bit) == 0) {
        log_.warn("wheel {} lost or silent at step {}: zero torque while it is (inverter off)", kWheelNames[w], k);
      } else if ((live_ & bit) == 0 && (live & bit) != 0) {
        log_.warn("wheel {} alive again at step {}", kWheelNames[w], k);
      }
      if ((live & bit) == 0) {
        torque_nm_[w] = 0.0;
        ++lost_wheel_steps_;
      }
    }
    live_ = live;
  }

  // caller holds mutex_: one plant step, the stage Simulation::step runs (sim/stages.hpp)
  void advance() {
    PerWheel<TorqueLimits> limits{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      // A wheel's torque is what its inverter says it gave; the plant still holds it to the drive's limits.
      limits[w] = drives_[w].torque_limits(state_.omega_rad_s[w]);
    }
    const stage::PlantInput pin = stage::plant_input(steer_rad_, cfg_.maneuver.mu, torque_nm_, limits);
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (pin.clamped[w]) {
        ++torque_clamped_[w];
        log_.warn("wheel {} step {}: torque {:.1f} N m beyond the drive's limits at {:.1f} rad/s, applied {:.1f} N m",
                  kWheelNames[w], k_, torque_nm_[w], state_.omega_rad_s[w], pin.vehicle.torque_nm[w]);
      }
    }
    const VehicleStepResult p = plant_.step(state_, pin.vehicle, cfg_.ts_s);
    state_ = p.next;
    ev4wd_PlantStep ps = to_idl(p, k_, plant_.kinetic_energy_j(state_), kinetic_start_j_);
    last_contact_ = p.contact;
    have_demand_ = false;
    have_torque_ = 0;
    ++k_;
    if (k_ < steps_) {
      publish_state();
    }
    ps.stamp_ns = now_ns();
    write_logged(ps_writer_, ps, log_);
    // Recorder-only telemetry: with batched writes (lockstep) sent every kTelemetryBatch steps, in one packet.
    if (k_ % kTelemetryBatch == 0 || k_ >= steps_) {
      ps_writer_.flush();
    }
  }

  // caller holds mutex_: VehicleState(k_) = state at the start of step k_
  void publish_state() {
    // The measurement Simulation::step gives its allocator: the quasi-static loads at the present accelerations and
    // the last step's tire quantities.
    ev4wd_VehicleState v =
        to_idl(stage::measure(plant_, state_, last_contact_), k_, static_cast<double>(k_) * cfg_.ts_s, steer_rad_);
    v.stamp_ns = now_ns();
    write_logged(vs_writer_, v, log_);
    vs_writer_.flush();
  }

  const ServiceOptions& o_;
  ServiceShell& shell_;
  SimConfig cfg_;
  VehiclePlant plant_;
  std::uint64_t steps_;
  VehicleState state_;
  double kinetic_start_j_;
  WheelContact last_contact_{};
  dds::Topic<ev4wd_VehicleState> vs_topic_;
  dds::Topic<ev4wd_MotionDemand> md_topic_;
  dds::Topic<ev4wd_WheelState> ws_topic_;
  dds::Topic<ev4wd_PlantStep> ps_topic_;
  dds::Writer<ev4wd_VehicleState> vs_writer_;
  dds::Writer<ev4wd_PlantStep> ps_writer_;
  dds::Reader<ev4wd_MotionDemand> md_reader_;
  dds::Reader<ev4wd_WheelState> ws_reader_;
  dds::WheelWriters ws_writers_;  ///< a wheel's state counts only from a writer in that wheel's partition
  dds::DataListener listener_;
  std::optional<dds::WriterMonitor> monitor_;
  bool fault_ = false;
  static constexpr int64_t kSilentPeriods = 20;
  int64_t period_ns_ = 1'000'000;
  PerWheel<int64_t> state_rx_ns_{};  ///< real time: started in a run in progress
  std::optional<WheelLiveliness> liveliness_;
  rt::OwnStallTracker stall_;  ///< real time: this process's own stalls
  OwnStallLog stall_log_;
  std::uint32_t live_ = 0xFU;
  std::uint64_t lost_wheel_steps_ = 0;
  mutable std::mutex mutex_;
  std::uint64_t k_ = 0;
  double steer_rad_ = 0.0;
  bool have_demand_ = false;
  std::uint32_t have_torque_ = 0;
  PerWheel<double> torque_nm_{};
  std::vector<PmsmCircuit> drives_;  ///< each wheel's drive model, for its torque limits
  PerWheel<std::uint64_t> torque_clamped_{};
  std::uint64_t rejected_ = 0;
  RateLimitedLog log_;
  rt::LatencyHistogram wake_late_;  ///< real time: how late each tick's wake-up was
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-plant: the vehicle plant (chassis, tires, wheel spin) as a DDS service"};
  ServiceOptions o;
  add_common_options(app, o);
  CLI11_PARSE(app, argc, argv);
  return serve("plant", o, [&] {
    ServiceShell shell("plant", ev4wd_ROLE_PLANT, {0}, o);
    PlantShell plant(o, shell);
    spdlog::info("scenario {}, {} steps, mode {}, domain {}", o.scenario, plant.steps(), o.mode, o.domain_id);
    const RunOutcome run = run_steps(shell, plant, o);
    plant.report_torque_checks();
    return finish_run(shell, run, plant.step(), plant.rejected(), plant.fault());
  });
}

// The recorder's intake (ev4wd-recorder): reliable KEEP_ALL readers of every per-step topic (no sample lost; the
// writers keep a deep history, runtime/shell.hpp), the mask of wheels whose WheelState writer is alive, and each
// received sample validated, converted (runtime/convert.hpp) and fed to the RecordAssembler (sim/record_assembler.hpp),
// which rebuilds the simulator's StepRecords: a sample that fails validation, or a WheelState from a writer outside its
// wheel's partition, is counted as rejected. Real time: a stall of the recorder itself (rt::OwnStallTracker) expired
// the leases it watches in its own view; the wheels alive before it stay alive for the assembler while it recovers,
// so that their steps wait for the samples still queued instead of being recorded without them.
#pragma once

#include <array>
#include <cstdint>

#include "dds/all.hpp"
#include "rt/own_stall.hpp"
#include "runtime/convert.hpp"
#include "runtime/shell.hpp"
#include "sim/record_assembler.hpp"
#include "sim/sim_config.hpp"

namespace ev4wd::svc {

/// Real time: the energy balance tolerance for `complete`. Latest-sample semantics: the plant applies the torque
/// of the last WheelState it has at its tick, so a late state makes the plant's step and the wheel's step disagree
/// (each wheel's energies are exact, the pairing is not), and a killed wheel's last torque acts until the plant
/// calls it silent (20 periods). Measured on 4 s of accel-lanechange-decel: 7e-4 with half the deadlines missed on
/// a loaded machine; ten wheel kill/restart cycles in 17 s: 1.5e-3 to 3.7e-3. A wheel recorded as absent while it
/// drove (the fault this guards against) was off by 4e-2 to 2e-1. Lockstep keeps ev4wd-sim's 1e-4.
inline constexpr double kRealtimeBalanceTolerance = 1e-2;

/// The assembler of a run of `cfg`: its steps, period and friction; in real time the looser balance tolerance.
[[nodiscard]] RecordAssemblerConfig assembler_config(const SimConfig& cfg, bool realtime);

/// The recorder's reader QoS for topic `kind`: the table's row with KEEP_ALL history, no deadline and an infinite
/// liveliness lease (request <= offer: it matches every writer's lease).
[[nodiscard]] dds::QosSpec keep_all(dds::TopicKind kind, dds::Clock clock);

/// A received sample into `a`: a valid one converted and added, an invalid one counted as rejected.
template <typename T>
void feed(RecordAssembler& a, const T& sample) {
  if (!valid(sample)) {
    a.reject();
    return;
  }
  a.add(to_sample(sample));
}
/// A WheelState: also rejected unless its writer writes in its wheel's partition (`speaks_for()`, asked of a valid
/// state only); `writer`, the writer's instance handle (a restarted wheel process has a new one).
template <typename SpeaksFor>
void feed(RecordAssembler& a, const ev4wd_WheelState& s, std::uint64_t writer, SpeaksFor&& speaks_for) {
  if (!valid(s) || !speaks_for()) {
    a.reject();
    return;
  }
  a.add(to_sample(s, writer));
}

class RecordIntake {
 public:
  /// `on_data` (with `arg`) is called when a WheelState arrives or a wheel's writer changes liveliness (the
  /// WriterMonitor's listener); the other readers are the caller's to listen to (readers()).
  RecordIntake(ServiceShell& shell, bool realtime, dds_on_data_available_fn on_data, void* arg);

  /// Every per-step topic's writers matched (o.wheel_writers WheelState writers).
  [[nodiscard]] bool matched(const ServiceOptions& o) const;
  /// The readers other than WheelState's (those a data listener wakes the recorder on).
  [[nodiscard]] std::array<const dds::Entity*, 4> readers() const {
    return {&vs_reader_, &md_reader_, &as_reader_, &ps_reader_};
  }

  /// Takes everything that arrived into `a` with the mask of wheels alive (logged when it changes; in real time with
  /// the lapses of an own stall put back), then emits the steps it completes.
  void drain(RecordAssembler& a);

  /// Real time: this process's own stalls (drain() is its tick: one slice of kStallPeriodNs).
  [[nodiscard]] const rt::OwnStallTracker& own_stalls() const { return stall_; }
  static constexpr std::int64_t kStallPeriodNs = 5'000'000;  ///< the recorder's poll slice: its "period"

 private:
  bool realtime_;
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
  dds::WriterMonitor monitor_;
  WheelLiveliness liveliness_;
  rt::OwnStallTracker stall_{own_stall_config(kStallPeriodNs)};
  OwnStallLog stall_log_;
  std::uint32_t last_live_ = 0;
};

}  // namespace ev4wd::svc

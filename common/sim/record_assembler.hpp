// Rebuilds the simulator's StepRecords from per-step samples that arrive separately, late, twice or never (the
// distributed recorder's bookkeeping, without DDS: the recorder service converts each sample to one of the structs
// below and feeds it here, with the mask of wheels whose WheelState writer is alive).
//
// Step k's record takes VehicleState(k), MotionDemand(k), AllocatorStatus(k), PlantStep(k) and, per wheel,
// WheelState(k + 1), which carries what the wheel did over step k. Records are emitted in step order once every
// required part is there; the per-wheel energies are summed in wheel order, as Simulation::step does.
//
// Which wheel states a step requires:
//  - a wheel whose writer is alive is required (waited for) from the first step it has not yet sent;
//  - a wheel whose writer is not alive and has sent nothing for step k is not waited for once the other streams
//    are `lost_wheel_hold_steps` ahead of k (a lapse of a live wheel's lease is not taken for a loss at once);
//  - a wheel that comes back (a new writer for it, or samples after its writer was seen lost) with a step gap:
//    the steps of the gap are recorded without it, and are not lost samples; from the step its samples resume it is
//    required again.
// A wheel's state that is present is always in its step's record. The steps recorded without a wheel are counted per
// wheel, as intervals.
//
// A step is complete when every required part arrived. Only complete steps enter the ledger (every summary figure:
// energies, tracking, torques, solve times); an incomplete step is counted, its missing parts are lost samples, and
// it reaches no figure (a missing MotionDemand would enter the tracking as a zero reference). The kinetic energy
// change is taken over the complete steps only (Ledger::resume_after_gap), so their energy balance is a balance of
// what they hold. A sample for a step already emitted is late: counted, never written into another step.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "core/types.hpp"
#include "sim/ledger.hpp"
#include "sim/record.hpp"
#include "sim/summary.hpp"

namespace ev4wd {

struct VehicleSample {
  std::uint64_t step = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
  double vx_m_s = 0.0;
  double vy_m_s = 0.0;
  double yaw_rate_rad_s = 0.0;
  PerWheel<double> omega_rad_s{};
};

struct DemandSample {
  std::uint64_t step = 0;
  double vx_ref_m_s = 0.0;
  double yaw_rate_ref_rad_s = 0.0;
  double steer_rad = 0.0;
  double fx_total_n = 0.0;
  double mz_nm = 0.0;
};

struct AllocatorSample {
  std::uint64_t step = 0;
  double fx_unallocated_n = 0.0;
  double mz_unallocated_nm = 0.0;
  std::uint32_t status = 0;
  std::uint32_t wheels_alive_mask = 0xFU;
  double solve_time_us = 0.0;
  int iterations = 0;
  bool solved = false;
  PerWheel<double> torque_planned_nm{};
};

struct PlantSample {
  std::uint64_t step = 0;
  PerWheel<double> fz_n{};
  PerWheel<double> fx_n{};
  PerWheel<double> fy_n{};
  PerWheel<double> slip_ratio{};
  PerWheel<double> slip_angle_rad{};
  double e_drive_j = 0.0;
  double e_slip_long_j = 0.0;
  double e_slip_lat_j = 0.0;
  double e_drag_j = 0.0;
  double e_rolling_j = 0.0;
  double kinetic_after_j = 0.0;  ///< at the end of the step
  double kinetic_start_j = 0.0;  ///< at the start of the run (same in every sample)
};

/// WheelState(step): the wheel's state after step - 1, and its energies over step - 1. Step 0 is the initial state
/// (no step behind it) and is ignored.
struct WheelSample {
  std::uint64_t step = 0;
  std::size_t wheel = 0;
  std::uint64_t writer = 0;  ///< identity of the writer that sent it (0: unknown); a new one means a restarted wheel
  double torque_nm = 0.0;
  double i_d_a = 0.0;
  double i_q_a = 0.0;
  double u_d_v = 0.0;
  double u_q_v = 0.0;
  std::uint32_t health = 0;
  double e_in_j = 0.0;
  double e_copper_j = 0.0;
  double e_series_j = 0.0;
  double e_iron_j = 0.0;
  double e_mech_j = 0.0;
  double e_magnetic_change_j = 0.0;
  double e_inverter_j = 0.0;  ///< part of e_in_j (from the DC bus)
};

struct RecordAssemblerConfig {
  std::uint64_t steps = 0;  ///< steps expected (0 .. steps - 1)
  double ts_s = 1e-3;
  double mu = 1.0;
  /// Steps pending at once; overflow policy: the oldest pending step is emitted (incomplete) to make room.
  std::size_t ring = 16384;
  /// A wheel that is not alive is not waited for at step k once a sample of step k + hold arrived on any stream.
  std::uint64_t lost_wheel_hold_steps = 200;
  /// `complete` needs the energy balance of the complete steps to close: energy_balance_rel_error (|residual| /
  /// max(|energy in|, dissipated)) at most this. ev4wd-sim closes to 7e-5 and better (docs/results-foundation.md).
  double balance_tolerance = 1e-4;
  /// Where the balance breaks: the residual of the complete steps is summed per bin of this many steps, and the
  /// bins with the largest |residual| are named (recorder.energy_balance_worst_steps, the warning).
  std::uint64_t balance_bin_steps = 100;
};

class RecordAssembler {
 public:
  enum Stream : std::size_t { kVehicle = 0, kDemand, kAllocator, kPlant, kWheel0, kStreams = kWheel0 + kWheels };

  /// Called with every emitted record in step order; `complete` false if a required part is missing (the record
  /// then holds zeros where that part would be, and is in no figure).
  using Sink = std::function<void(const StepRecord& r, bool complete)>;

  explicit RecordAssembler(const RecordAssemblerConfig& config, Sink sink = {});

  /// Bit w: wheel w's WheelState writer is alive. Call whenever it may have changed (and before feeding samples).
  void set_live_mask(std::uint32_t mask);
  void add(const VehicleSample& s);
  void add(const DemandSample& s);
  void add(const AllocatorSample& s);
  void add(const PlantSample& s);
  void add(const WheelSample& s);
  /// A sample that failed validation (counted in samples_received and samples_rejected).
  void reject() {
    ++received_;
    ++rejected_;
  }
  /// Emits what is complete (add() does too; call after set_live_mask, or periodically).
  void emit_ready();
  /// End of the run: emits every pending step up to the last one seen, complete or not.
  void finish();

  [[nodiscard]] std::uint64_t next_step() const { return next_; }
  [[nodiscard]] bool done() const { return next_ >= cfg_.steps; }
  /// The complete steps (every summary figure comes from it).
  [[nodiscard]] const Ledger& ledger() const { return ledger_; }
  [[nodiscard]] std::uint64_t steps_recorded() const { return recorded_; }
  [[nodiscard]] std::uint64_t steps_complete() const { return ledger_.steps(); }
  [[nodiscard]] std::uint64_t samples_lost() const { return lost_; }
  [[nodiscard]] std::uint64_t samples_late() const { return late_; }
  [[nodiscard]] std::uint64_t samples_out_of_order() const { return out_of_order_; }
  [[nodiscard]] std::uint64_t samples_received() const { return received_; }
  /// The balance of the complete steps is known (every run of complete steps starts where a plant state is known).
  [[nodiscard]] bool balance_known() const { return kinetic_known_; }
  [[nodiscard]] bool balance_closes() const;
  /// Every expected step recorded, complete, no sample lost, and the balance closes.
  [[nodiscard]] bool complete() const;
  /// Per wheel, the intervals [first, last] of steps recorded without it.
  [[nodiscard]] const std::vector<std::pair<std::uint64_t, std::uint64_t>>& wheel_absence(std::size_t w) const {
    return absent_[w];
  }

  /// summary.json: make_summary over the complete steps, `steps` / `sim_time_s` / `realtime_factor` over the steps
  /// recorded, the `recorder` block and, if not complete, a top-level `warning`.
  [[nodiscard]] nlohmann::json summary(const SummaryMeta& meta) const;
  [[nodiscard]] nlohmann::json recorder_json() const;
  /// The bins of steps whose residual is largest (at most kWorstBins, by |residual|, none that is zero):
  /// [{"first_step", "last_step", "residual_kj"}].
  [[nodiscard]] nlohmann::json worst_balance_steps() const;
  static constexpr std::size_t kWorstBins = 3;

 private:
  struct Slot {
    std::uint64_t k = ~0ULL;
    std::uint32_t have = 0;
    StepRecord r;
    PerWheel<std::array<double, 7>>
        e{};  // e_in (DC bus), e_copper, e_series, e_iron, e_mech, e_magnetic_change, e_inverter
  };
  struct WheelTrack {
    std::uint64_t expected = 0;  ///< first record step with no sample yet (the step after the last one received)
    std::uint64_t writer = 0;    ///< writer of the last sample
    bool lost_seen = false;      ///< its writer was seen not alive after its last sample
    std::vector<std::pair<std::uint64_t, std::uint64_t>> exempt;  ///< gaps of a rejoin: recorded without it
  };

  /// The slot for record step k of `stream`, nullptr if k was emitted already (counted late) or is out of range.
  Slot* slot_for(std::size_t stream, std::uint64_t k);
  [[nodiscard]] std::uint32_t required(std::uint64_t k, bool forced) const;
  void emit_next(bool forced);
  void note_absent(std::size_t w, std::uint64_t k);

  RecordAssemblerConfig cfg_;
  Sink sink_;
  Ledger ledger_;
  std::vector<Slot> slots_;
  std::array<std::uint64_t, kStreams> expected_{};
  PerWheel<WheelTrack> wheels_{};
  std::array<std::vector<std::pair<std::uint64_t, std::uint64_t>>, kWheels> absent_{};
  std::uint32_t live_ = 0;
  std::uint64_t next_ = 0;
  std::uint64_t max_seen_ = 0;
  bool seen_any_ = false;
  std::uint64_t recorded_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t late_ = 0;
  std::uint64_t out_of_order_ = 0;
  bool kinetic_start_set_ = false;
  bool kinetic_known_ = true;
  std::vector<double> bin_residual_j_;  ///< the balance residual of the complete steps, per balance_bin_steps
  double residual_after_j_ = 0.0;       ///< the ledger's residual after the last step added
  bool last_in_ledger_ = true;          ///< the previous step emitted is in the ledger (no gap to bridge)
  bool last_plant_known_ = false;       ///< the previous step emitted had its PlantStep
  double last_kinetic_after_j_ = 0.0;   ///< its kinetic energy at the end
};

}  // namespace ev4wd

// ev4wd's one wiring of the components (Drake style): motion -> allocator -> four wheel units -> vehicle plant,
// one control step at a time. The single-process simulator ev4wd-sim runs it; the distributed system must
// reproduce it. DDS is only the transport: nothing here knows about it.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>

#include "alloc/strategy.hpp"
#include "control/motion.hpp"
#include "control/wheel_unit.hpp"
#include "model/vehicle.hpp"
#include "sim/ledger.hpp"
#include "sim/record.hpp"
#include "sim/sim_config.hpp"

namespace ev4wd {

/// The components and their states at one instant. Exposed so that services and tests can drive single steps.
class Simulation {
 public:
  explicit Simulation(const SimConfig& cfg);

  /// Run to the end of the maneuver. `observer` sees every step's record (may be empty).
  void run(const std::function<void(const StepRecord&)>& observer);

  /// One step; returns its record.
  const StepRecord& step();

  [[nodiscard]] bool finished() const { return k_ >= steps_total_; }
  [[nodiscard]] std::uint64_t steps_total() const { return steps_total_; }
  [[nodiscard]] std::uint64_t steps_done() const { return k_; }
  [[nodiscard]] const Ledger& ledger() const { return ledger_; }
  [[nodiscard]] const SimConfig& config() const { return cfg_; }
  [[nodiscard]] const VehicleState& vehicle_state() const { return vehicle_state_; }
  [[nodiscard]] const AllocationStrategy& strategy() const { return *strategy_; }
  /// What the allocator was given in the last step (benchmarks replay these).
  [[nodiscard]] const AllocationInput& last_allocation_input() const { return alloc_in_; }
  /// Steps per wheel in which the plant clamped the wheel's torque to the drive's limits (check_wheel_torque).
  [[nodiscard]] const PerWheel<std::uint64_t>& plant_torque_clamped() const { return plant_torque_clamped_; }

 private:
  SimConfig cfg_;
  VehiclePlant plant_;
  MotionController motion_;
  std::unique_ptr<AllocationStrategy> strategy_;
  std::vector<WheelUnit> wheels_;
  VehicleState vehicle_state_;
  MotionState motion_state_;
  PerWheel<WheelUnitState> wheel_states_{};
  WheelContact last_contact_{};  ///< of the last step (the allocator's measurement of the lateral forces)
  PerWheel<std::uint64_t> plant_torque_clamped_{};
  Ledger ledger_;
  StepRecord record_;
  AllocationInput alloc_in_;
  std::uint64_t k_ = 0;
  std::uint64_t steps_total_ = 0;
};

}  // namespace ev4wd

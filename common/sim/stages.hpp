// The stages of one control step as ev4wd's one wiring runs them: the plant's measurement, motion, allocation, the
// wheels, the plant. Simulation::step calls them in one process; each service calls its own stage, and DDS carries
// the structs between them (the IDL fields are these doubles, passed unchanged: runtime/shell.hpp). The lockstep
// run of the distributed system equals ev4wd-sim because both run this code, not a copy of it.
#pragma once

#include <cstdint>
#include <vector>

#include "alloc/strategy.hpp"
#include "control/motion.hpp"
#include "control/wheel_unit.hpp"
#include "core/types.hpp"
#include "model/vehicle.hpp"

namespace ev4wd::stage {

/// What the plant publishes at the start of step k (VehicleState): the state, the quasi-static vertical loads at the
/// present accelerations (the allocator's input) and the tire quantities of the last step.
struct VehicleMeasurement {
  VehicleState state;
  PerWheel<double> fz_n{};
  WheelContact last_contact{};  ///< of step k - 1 (zero before the first): fy_n is seed 001's eq. 24 measurement
};

/// The measurement of state `s`, with `last_contact` the contact of the step that led to it.
[[nodiscard]] VehicleMeasurement measure(const VehiclePlant& plant, const VehicleState& s,
                                         const WheelContact& last_contact);

/// Motion's stage: the demand of step k (t = k ts) from the measured state; `fb` is the allocator's word on its
/// last step (real time), none in lockstep and in ev4wd-sim.
[[nodiscard]] MotionDemandOut motion(const MotionController& controller, MotionState& state, std::uint64_t k,
                                     double ts_s, const VehicleState& measured, const AllocationFeedback& fb = {});

/// What a wheel says of itself at the start of a step (WheelState): the measured currents and the mean torque of
/// the step before.
struct WheelReport {
  double i_d_a = 0.0;
  double i_q_a = 0.0;
  double torque_nm = 0.0;
};
[[nodiscard]] WheelReport wheel_report(const WheelUnitState& state);

/// The allocator's input of step k: the demand, the measurement, every wheel's report and its drive's torque
/// limits at the measured speed, every wheel alive. The allocator service then marks the wheels it left out.
[[nodiscard]] AllocationInput allocation_input(std::uint64_t k, double ts_s, double mu, const MotionDemandOut& demand,
                                               const VehicleMeasurement& v, const PerWheel<WheelReport>& wheels,
                                               const std::vector<WheelUnit>& units);

/// The energy a wheel's drive took from the DC bus in a step: the motor's terminal energy plus the inverter's
/// losses (what WheelState's e_in_j carries and the ledger books as the battery's).
[[nodiscard]] inline double dc_bus_energy_j(const WheelStepOutput& o) {
  return o.motor.e_in_j + o.motor.e_inverter_j;
}

/// The plant's input: each wheel's torque as its drive says it gave, held to the drive's limits at the present
/// speed (check_wheel_torque: never active while the wheel units keep their limits; it guards the plant against a
/// wheel process that does not).
struct PlantInput {
  VehicleInput vehicle;
  PerWheel<bool> clamped{};
};
[[nodiscard]] PlantInput plant_input(double steer_rad, double mu, const PerWheel<double>& torque_nm,
                                     const PerWheel<TorqueLimits>& limits);

}  // namespace ev4wd::stage

namespace ev4wd {

/// The state of wheel `w` at the start of a run: at rest it is zero; rolling at v0 it is the steady state that
/// holds the speed (each wheel carries a quarter of the resistances). ev4wd-sim and the wheel service use it.
[[nodiscard]] WheelUnitState initial_wheel_state(const WheelUnit& unit, const VehiclePlant& plant,
                                                 const VehicleParams& vehicle, double initial_speed_m_s, std::size_t w,
                                                 const VehicleState& start);

}  // namespace ev4wd

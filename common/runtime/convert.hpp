// IDL <-> component conversions, every one of them: what a service takes from DDS becomes a component's input
// struct, what a component computed becomes the sample a service writes. Doubles pass unchanged; the fields a
// service adds itself (stamps, its own counters, health bits from its own checks) are the caller's, said per
// function. No allocation, never throws.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "control/wheel_unit.hpp"
#include "core/names.hpp"
#include "dds/topics.hpp"
#include "model/vehicle.hpp"
#include "sim/record_assembler.hpp"
#include "sim/stages.hpp"

namespace ev4wd {
struct AllocationOutput;  // alloc/strategy.hpp (a plain struct: the runtime links no strategy)
}

namespace ev4wd::svc {

// --- commands: allocator -> wheel ---

/// The command modes' names (--command-modes, the spy): "torque", "voltage", "safe".
inline constexpr std::array<NamedValue<ev4wd_CommandMode>, 3> kCommandModeNames{
    {{ev4wd_MODE_TORQUE, "torque"}, {ev4wd_MODE_VOLTAGE, "voltage"}, {ev4wd_MODE_SAFE, "safe"}}};

[[nodiscard]] ev4wd_CommandMode to_idl(WheelMode m);
/// TORQUE and VOLTAGE as such, anything else safe state.
[[nodiscard]] WheelMode to_component(ev4wd_CommandMode m);
[[nodiscard]] WheelCommandIn to_component(const ev4wd_WheelCommand& c);
/// The command `c` of wheel `wheel` at `step`. The caller's: stamp_ns and state_stamp_ns.
[[nodiscard]] ev4wd_WheelCommand to_idl(const WheelCommandIn& c, std::size_t wheel, std::uint64_t step);

/// The status of the allocation `a` of `step`. The caller's: stamp_ns, wheels_alive_mask, rejected_inputs,
/// deadline_misses and loop_latency_us.
[[nodiscard]] ev4wd_AllocatorStatus to_idl(const AllocationOutput& a, std::uint64_t step);

// --- wheel -> allocator, plant, recorder ---

/// WheelState(step): `state`, the unit's state at the start of `step`, and `o`, what it did over step - 1 (at
/// `omega_m_rad_s`, each step `ts_s` long), with the torque limits `limits`. Powers and energies from the DC bus,
/// as Simulation::step books them: the motor's terminal energy plus the inverter's losses. The caller's: health
/// bits beyond the unit's, loop_latency_us, deadline_misses, rejected_samples, stamp_ns.
[[nodiscard]] ev4wd_WheelState to_idl(const WheelUnitState& state, const WheelStepOutput& o, const TorqueLimits& limits,
                                      std::size_t wheel, std::uint64_t step, double omega_m_rad_s, double ts_s);

// --- plant -> the others ---

/// VehicleState(step): the measurement `m` of the state at the start of `step` (the state, the quasi-static loads,
/// the last step's tire quantities; stage::measure), at t = `t_s`, with the steering `steer_rad` the plant was last
/// given. The caller's: stamp_ns.
[[nodiscard]] ev4wd_VehicleState to_idl(const stage::VehicleMeasurement& m, std::uint64_t step, double t_s,
                                        double steer_rad);
/// PlantStep(step): what the plant's step `p` did (tire forces and slips as applied, energies), with the kinetic
/// energy after it and at the start of the run. The caller's: stamp_ns.
[[nodiscard]] ev4wd_PlantStep to_idl(const VehicleStepResult& p, std::uint64_t step, double kinetic_after_j,
                                     double kinetic_start_j);
[[nodiscard]] VehicleState to_model(const ev4wd_VehicleState& s);
/// The allocator's view of VehicleState: the state, the vertical loads and the last step's tire quantities.
[[nodiscard]] stage::VehicleMeasurement to_measurement(const ev4wd_VehicleState& s);

// --- motion -> allocator, plant ---

/// The part of MotionDemand the allocator uses (the demanded force and moment, the steering) and the references.
[[nodiscard]] MotionDemandOut to_demand(const ev4wd_MotionDemand& m);
/// MotionDemand(step): motion's demand `d`; `finished` on the run's last step. The caller's: stamp_ns.
[[nodiscard]] ev4wd_MotionDemand to_idl(const MotionDemandOut& d, std::uint64_t step, bool finished);

// --- wheel -> allocator ---

/// What a wheel said of itself (WheelState): measured currents and mean torque.
[[nodiscard]] stage::WheelReport to_report(const ev4wd_WheelState& s);

// --- the recorder's samples (sim/record_assembler.hpp) ---

[[nodiscard]] VehicleSample to_sample(const ev4wd_VehicleState& v);
[[nodiscard]] DemandSample to_sample(const ev4wd_MotionDemand& d);
/// `solved`: a solver ran, or a solve time was reported (as Simulation::step).
[[nodiscard]] AllocatorSample to_sample(const ev4wd_AllocatorStatus& a);
[[nodiscard]] PlantSample to_sample(const ev4wd_PlantStep& p);
/// `writer`: the instance handle of the writer it came from (a restarted wheel process has a new one).
[[nodiscard]] WheelSample to_sample(const ev4wd_WheelState& s, std::uint64_t writer);

}  // namespace ev4wd::svc

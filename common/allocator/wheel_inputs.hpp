// Real time: what the allocator saw at a tick (WheelSet's input: liveliness, freshness by wall time and on its own
// running time, its own stall, each wheel's latest state). The tick's wheel set in the allocation input: the wheels the
// allocator allocates over (wheelset/wheel_set.hpp in real time; every wheel in lockstep), each wheel's torque limits
// scaled by its rejoin ramp (WheelAdmission::ramp) and, in real time, what the wheels report of their drives: a derated
// wheel's limits cut to the fraction it reports, a stuck wheel allocated as a known disturbance (alive, its torque
// fixed; docs/faults.md). No allocation.
#pragma once

#include <cstdint>

#include "alloc/strategy.hpp"
#include "allocator/inputs.hpp"
#include "core/types.hpp"
#include "dds/topics.hpp"
#include "rt/own_stall.hpp"
#include "wheelset/wheel_set.hpp"

namespace ev4wd::svc {

/// A wheel whose latest state is older than this many periods is stale.
inline constexpr std::int64_t kStalePeriods = 5;

/// At tick k: `seen_live`, the wheels with an alive WheelState writer (read before the clock gave `now_ns`: a stop
/// between the two shows as a gap of this tick), `stall`, this process's own stalls (ticked at k), and `inputs`:
/// freshness (kStalePeriods of `period_ns`) by wall time and on the running time (a wheel that died inside a stall is
/// stale as soon after it as without one; a live one has sent states that are taken at once), each wheel's latest
/// state.
[[nodiscard]] WheelSighting sight(std::uint64_t k, std::int64_t now_ns, std::uint32_t seen_live,
                                  const rt::OwnStallTracker& stall, const AllocatorInputs& inputs,
                                  std::int64_t period_ns);

/// On `in.wheels` (from stage::allocation_input): wheel w alive if bit w of `alive` is set, its limits times
/// ramp[w]; with `realtime`, also the derating its latest state's health reports (`states`) and the wheels of
/// `stuck` alive with their torque fixed. Returns true if a wheel is derated or stuck (the allocation is degraded).
bool apply_wheel_set(AllocationInput& in, std::uint32_t alive, std::uint32_t stuck, const PerWheel<double>& ramp,
                     const PerWheel<ev4wd_WheelState>& states, bool realtime);

}  // namespace ev4wd::svc

#include "allocator/wheel_inputs.hpp"

#include "control/wheel_fault.hpp"

namespace ev4wd::svc {

WheelSighting sight(std::uint64_t k, std::int64_t now_ns, std::uint32_t seen_live, const rt::OwnStallTracker& stall,
                    const AllocatorInputs& inputs, std::int64_t period_ns) {
  const std::int64_t max_age_ns = kStalePeriods * period_ns;
  WheelSighting seen;
  seen.k = k;
  seen.now_ns = now_ns;
  seen.seen_live = seen_live;
  seen.recovering = stall.recovering(now_ns);
  seen.seen_fresh = inputs.staleness().fresh_mask_by_time(now_ns, max_age_ns);
  seen.fresh = stall.freshness(inputs.staleness().taken_ns(), now_ns, max_age_ns).fresh;
  for (std::size_t w = 0; w < kWheels; ++w) {
    seen.state_step[w] = inputs.wheels()[w].step;
    seen.state_health[w] = inputs.wheels()[w].health;
  }
  seen.last_stall = stall.last();
  return seen;
}

bool apply_wheel_set(AllocationInput& in, std::uint32_t alive, std::uint32_t stuck, const PerWheel<double>& ramp,
                     const PerWheel<ev4wd_WheelState>& states, bool realtime) {
  bool degraded = false;
  for (std::size_t w = 0; w < kWheels; ++w) {
    WheelFeedback& f = in.wheels[w];
    f.limits.max_nm *= ramp[w];  // 1 except while a rejoined wheel's share ramps up (real time)
    f.limits.min_nm *= ramp[w];
    f.alive = ((alive >> w) & 1U) != 0;
    if (realtime) {
      const double fraction = derate_fraction(states[w].health);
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
  return degraded;
}

}  // namespace ev4wd::svc

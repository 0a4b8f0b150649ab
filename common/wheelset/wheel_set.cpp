#include "wheelset/wheel_set.hpp"

namespace ev4wd {

WheelChoice WheelSet::tick(const WheelSighting& s) {
  const std::uint32_t live = own_live_.filter(s.seen_live, s.recovering);
  std::uint32_t alive = live & s.fresh;
  losses_.own_stall_tick(s.k, s.recovering, alive & ~(s.seen_live & s.seen_fresh), s.last_stall);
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
    lost |= (s.state_health[w] & wheel_health::kTorqueLost) != 0 ? (1U << w) : 0U;
    stuck |= (s.state_health[w] & wheel_health::kTorqueStuck) != 0 ? (1U << w) : 0U;
  }
  const std::uint32_t usable = alive;
  WheelChoice c;
  c.alive = admission_.admit(s.k, alive & ~lost & ~stuck, live, lost | stuck, s.state_step, s.state_health);
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (((admission_.readmitted() >> w) & 1U) != 0) {
      losses_.readmitted(w, s.k, s.now_ns);
    }
  }
  c.stuck = stuck & usable;
  losses_.tick(s.k, s.now_ns, live, c.alive);
  return c;
}

}  // namespace ev4wd

// Real time: the allocator's wheel set of one tick. From what the allocator sees (the wheels' liveliness, the
// freshness of their states, its own stalls, the drive faults the wheels report) to the wheels the allocation is
// over, the stuck ones it is given as known disturbances, and the share of a rejoining wheel (WheelAdmission);
// every change is booked in the WheelLossLog. After a stall of the allocator itself (its Cyclone threads
// included), the leases it watches expired and its inputs went stale in its own view: the wheels alive before the
// stall stay so while it catches up and for a grace after it (rt::OwnStallTracker); a wheel that really died in it
// is left out when stale and lost once the grace is over. Fixed size, no allocation in tick(). Not thread-safe.
#pragma once

#include <cstdint>

#include "core/types.hpp"
#include "rt/own_stall.hpp"
#include "wheelset/wheel_admission.hpp"
#include "wheelset/wheel_loss_log.hpp"

namespace ev4wd {

/// What the allocator saw at tick k.
struct WheelSighting {
  std::uint64_t k = 0;
  int64_t now_ns = 0;                    ///< CLOCK_MONOTONIC, read after the liveliness
  std::uint32_t seen_live = 0;           ///< wheels with an alive WheelState writer (WriterMonitor)
  std::uint32_t seen_fresh = 0;          ///< wheels with a state within 5 periods of wall time
  std::uint32_t fresh = 0;               ///< the same on this process's running time (its own stall's gap not counted)
  bool recovering = false;               ///< inside the recovery of an own stall (rt::OwnStallTracker::recovering)
  rt::OwnStall last_stall{};             ///< the last own stall (rt::OwnStallTracker::last)
  PerWheel<std::uint64_t> state_step{};  ///< the step of each wheel's latest WheelState
  PerWheel<std::uint32_t> state_health{};  ///< its health bits (wheel_health)
};

struct WheelChoice {
  std::uint32_t alive = 0;  ///< the wheels allocated over
  std::uint32_t stuck = 0;  ///< alive and fresh wheels whose torque is stuck: known disturbances, not allocated
};

class WheelSet {
 public:
  WheelChoice tick(const WheelSighting& s);

  /// The factor on each wheel's torque limits (WheelAdmission::ramp).
  [[nodiscard]] const PerWheel<double>& ramp() const { return admission_.ramp(); }
  [[nodiscard]] WheelLossLog& losses() { return losses_; }
  [[nodiscard]] const WheelLossLog& losses() const { return losses_; }

 private:
  WheelAdmission admission_;
  WheelLossLog losses_;
  rt::OwnLapses own_live_;        ///< the wheels' liveliness, with the lapses inside an own stall put back
  std::uint32_t last_alive_ = 0;  ///< the wheel set of the previous tick
};

}  // namespace ev4wd

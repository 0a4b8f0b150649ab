// The allocator's inputs of the step in progress: the latest VehicleState and MotionDemand and each wheel's latest
// WheelState, with when each wheel's was taken (its freshness). Lockstep keeps a sample of the step in progress or a
// later one (never an older one) and acts on step k once every input of k is in; real time keeps the latest and, at
// tick k, waits for the states the wheels published at their tick k. The samples are validated before (the
// service's intake); no DDS here. No allocation; not thread-safe (the service holds its mutex).
#pragma once

#include <cstdint>

#include "core/types.hpp"
#include "dds/staleness.hpp"
#include "dds/topics.hpp"

namespace ev4wd::svc {

class AllocatorInputs {
 public:
  /// `k`: the step in progress; `realtime`: keep the latest sample whatever its step.
  void offer(const ev4wd_VehicleState& v, std::uint64_t k, bool realtime);
  void offer(const ev4wd_MotionDemand& d, std::uint64_t k, bool realtime);
  /// A wheel's state (s.wheel < kWheels), taken at `now_ns`: kept as the others are, and then its wheel's freshness
  /// is marked. Returns true if it was kept.
  bool offer(const ev4wd_WheelState& s, std::uint64_t k, bool realtime, std::int64_t now_ns);

  /// A VehicleState and a MotionDemand have arrived (real time allocates only then).
  [[nodiscard]] bool have_vehicle_and_demand() const { return have_vs_ && have_md_; }
  /// Lockstep: the wheels whose state of step k is in (bit w).
  [[nodiscard]] std::uint32_t wheels_at(std::uint64_t k) const;
  /// Lockstep: every input of step k is in.
  [[nodiscard]] bool complete_at(std::uint64_t k) const;
  /// Lockstep: the inputs of step k not yet in (ServiceStatus.waiting_for: waiting:: bits).
  [[nodiscard]] std::uint32_t waiting(std::uint64_t k) const;
  /// Real time: the wheels whose state of tick k is in (published by the wheel at its tick k: WheelState(k + 1)).
  [[nodiscard]] std::uint32_t wheels_of_tick(std::uint64_t k) const;

  /// The largest loop latency and the sum of the deadline misses the wheels' latest states report.
  [[nodiscard]] double wheel_loop_latency_us() const;
  [[nodiscard]] std::uint32_t wheel_deadline_misses() const;

  [[nodiscard]] const ev4wd_VehicleState& vehicle() const { return vs_; }
  [[nodiscard]] const ev4wd_MotionDemand& demand() const { return md_; }
  [[nodiscard]] const PerWheel<ev4wd_WheelState>& wheels() const { return ws_; }
  /// When each wheel's latest state was taken (real time: freshness).
  [[nodiscard]] const dds::Staleness<kWheels>& staleness() const { return staleness_; }

 private:
  ev4wd_VehicleState vs_{};
  ev4wd_MotionDemand md_{};
  PerWheel<ev4wd_WheelState> ws_{};
  bool have_vs_ = false;
  bool have_md_ = false;
  PerWheel<bool> have_ws_{};
  dds::Staleness<kWheels> staleness_;
};

}  // namespace ev4wd::svc

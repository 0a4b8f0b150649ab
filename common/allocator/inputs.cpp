#include "allocator/inputs.hpp"

#include <algorithm>

#include "runtime/shell.hpp"

namespace ev4wd::svc {

void AllocatorInputs::offer(const ev4wd_VehicleState& v, std::uint64_t k, bool realtime) {
  if (realtime || v.step >= k) {
    vs_ = v;
    have_vs_ = true;
  }
}

void AllocatorInputs::offer(const ev4wd_MotionDemand& d, std::uint64_t k, bool realtime) {
  if (realtime || d.step >= k) {
    md_ = d;
    have_md_ = true;
  }
}

bool AllocatorInputs::offer(const ev4wd_WheelState& s, std::uint64_t k, bool realtime, std::int64_t now_ns) {
  if (!realtime && s.step < k) {
    return false;
  }
  ws_[s.wheel] = s;
  have_ws_[s.wheel] = true;
  staleness_.mark(s.wheel, now_ns, s.step);
  return true;
}

std::uint32_t AllocatorInputs::wheels_at(std::uint64_t k) const {
  std::uint32_t m = 0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    m |= have_ws_[w] && ws_[w].step == k ? (1U << w) : 0U;
  }
  return m;
}

bool AllocatorInputs::complete_at(std::uint64_t k) const {
  return have_vs_ && have_md_ && vs_.step == k && md_.step == k && wheels_at(k) == 0xFU;
}

std::uint32_t AllocatorInputs::waiting(std::uint64_t k) const {
  std::uint32_t m = have_vs_ && vs_.step == k ? 0U : waiting::kVehicleState;
  m |= have_md_ && md_.step == k ? 0U : waiting::kMotionDemand;
  const std::uint32_t wheels = wheels_at(k);
  for (std::size_t w = 0; w < kWheels; ++w) {
    m |= ((wheels >> w) & 1U) != 0 ? 0U : (waiting::kWheelState0 << w);
  }
  return m;
}

std::uint32_t AllocatorInputs::wheels_of_tick(std::uint64_t k) const {
  std::uint32_t have = 0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    have |= ws_[w].step >= k + 1 ? (1U << w) : 0U;
  }
  return have;
}

double AllocatorInputs::wheel_loop_latency_us() const {
  double latency_us = 0.0;
  for (const auto& s : ws_) {
    latency_us = std::max(latency_us, s.loop_latency_us);
  }
  return latency_us;
}

std::uint32_t AllocatorInputs::wheel_deadline_misses() const {
  std::uint32_t misses = 0;
  for (const auto& s : ws_) {
    misses += s.deadline_misses;
  }
  return misses;
}

}  // namespace ev4wd::svc

// Application-level staleness: a slot (e.g. a wheel) is fresh while its last sample is recent enough, in time
// (real-time clock) or in steps (lockstep clock). Complements WriterMonitor: a writer can be alive and still
// send nothing useful (stuck loop), and staleness needs no DDS status at all. Fixed size, no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace ev4wd::dds {

template <std::size_t N>
class Staleness {
  static_assert(N <= 32, "masks are 32 bits");

 public:
  /// Record a sample for `slot` received at `now_ns` (any monotonic clock) carrying step `step`.
  void mark(std::size_t slot, int64_t now_ns, uint64_t step) noexcept {
    if (slot < N) {
      last_ns_[slot] = now_ns;
      last_step_[slot] = step;
      seen_[slot] = true;
    }
  }
  /// Real-time clock: fresh if seen and not older than max_age_ns.
  [[nodiscard]] bool fresh_by_time(std::size_t slot, int64_t now_ns, int64_t max_age_ns) const noexcept {
    return slot < N && seen_[slot] && now_ns - last_ns_[slot] <= max_age_ns;
  }
  /// Lockstep clock: fresh if its last step is at most max_lag_steps behind `step`.
  [[nodiscard]] bool fresh_by_step(std::size_t slot, uint64_t step, uint64_t max_lag_steps) const noexcept {
    return slot < N && seen_[slot] && last_step_[slot] + max_lag_steps >= step;
  }
  [[nodiscard]] uint32_t fresh_mask_by_time(int64_t now_ns, int64_t max_age_ns) const noexcept {
    uint32_t m = 0;
    for (std::size_t i = 0; i < N; ++i) {
      m |= fresh_by_time(i, now_ns, max_age_ns) ? (1U << i) : 0U;
    }
    return m;
  }
  [[nodiscard]] uint32_t fresh_mask_by_step(uint64_t step, uint64_t max_lag_steps) const noexcept {
    uint32_t m = 0;
    for (std::size_t i = 0; i < N; ++i) {
      m |= fresh_by_step(i, step, max_lag_steps) ? (1U << i) : 0U;
    }
    return m;
  }
  [[nodiscard]] uint64_t last_step(std::size_t slot) const noexcept { return slot < N ? last_step_[slot] : 0; }
  /// When the last sample of `slot` was recorded (0 if none).
  [[nodiscard]] int64_t last_ns(std::size_t slot) const noexcept { return slot < N ? last_ns_[slot] : 0; }
  [[nodiscard]] bool seen(std::size_t slot) const noexcept { return slot < N && seen_[slot]; }
  /// When each slot's last sample was recorded (0 if none; a clock that reads 0 would make a sample unseen here).
  [[nodiscard]] const std::array<int64_t, N>& taken_ns() const noexcept { return last_ns_; }
  void reset() noexcept { *this = Staleness{}; }

 private:
  std::array<int64_t, N> last_ns_{};
  std::array<uint64_t, N> last_step_{};
  std::array<bool, N> seen_{};
};

}  // namespace ev4wd::dds

// A service's own stalls: the gaps in its own loop (the process stopped, or not scheduled, for many periods), measured
// on CLOCK_MONOTONIC from one tick's judgement to the next. While a process is stalled, its DDS threads are stalled
// too: the liveliness leases it watches expire in its own view and its inputs look stale, although their writers
// never stopped. What falls inside its own gap, and a short grace after it, is the service's, not its inputs':
// OwnStallTracker says when a loop is recovering from a stall of its own and which input lapses are therefore its
// own (mask_own_lapses), so that a consumer keeps the inputs that were alive before the stall instead of declaring
// them lost. An input that really died during the stall is still lost once the grace is over (its writer stays not
// alive, its samples stay stale). Fixed size, no allocation, never throws: safe in a control loop. Not thread-safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <span>

namespace ev4wd::rt {

struct OwnStallConfig {
  std::int64_t period_ns = 1'000'000;          ///< the loop's period
  std::int64_t min_gap_ns = 10'000'000;        ///< a gap between two ticks longer than this is a stall (10 periods)
  std::int64_t grace_ns = 20'000'000;          ///< after the loop is back on time, lapses still count as its own
  std::int64_t caught_up_late_ns = 2'000'000;  ///< a tick less late than this is back on time (the catch-up ended)
  std::int64_t max_catch_up_ns = 50'000'000;   ///< a catch-up longer than this ends anyway (an overloaded loop)
};

/// One stall of the loop: the last tick before the gap and the first after it, and when the loop was back on time.
struct OwnStall {
  std::uint64_t step_before = 0;     ///< the last tick judged before the gap
  std::uint64_t step_resumed = 0;    ///< the first tick judged after it
  std::int64_t start_ns = 0;         ///< the judgement of step_before (CLOCK_MONOTONIC)
  std::int64_t end_ns = 0;           ///< the judgement of step_resumed
  std::uint64_t caught_up_step = 0;  ///< the first tick back on time (0 while catching up)
  std::int64_t caught_up_ns = 0;
  [[nodiscard]] std::int64_t gap_ns() const noexcept { return end_ns - start_ns; }
};

/// Which inputs have a sample (`seen`) and which of them are fresh (OwnStallTracker::freshness); stale(): seen and
/// too old.
struct Freshness {
  std::uint32_t seen = 0;
  std::uint32_t fresh = 0;
  [[nodiscard]] std::uint32_t stale() const noexcept { return seen & ~fresh; }
};

/// One input mask with the lapses that are the loop's own put back: outside a recovery the mask itself (and it is
/// remembered); inside one (OwnStallTracker::recovering), the mask plus the inputs that were set at the last tick
/// before the stall (an input that was already lost before it stays lost). One per mask a loop judges (e.g. the
/// wheels' liveliness and their freshness, which lapse for different reasons before a stall).
class OwnLapses {
 public:
  [[nodiscard]] std::uint32_t filter(std::uint32_t mask, bool recovering) noexcept {
    if (have_ && recovering) {
      return mask | before_;
    }
    before_ = mask;
    have_ = true;
    return mask;
  }

 private:
  std::uint32_t before_ = 0;
  bool have_ = false;
};

class OwnStallTracker {
 public:
  /// The kKept longest stalls are kept (count, longest, total: every one): on a loaded machine short stalls are
  /// many, and the long one a fault made must not be crowded out by them.
  static constexpr std::size_t kKept = 64;

  explicit OwnStallTracker(OwnStallConfig config = {}) noexcept : cfg_(config) {}

  /// At every tick, right before the loop judges its inputs: the tick's step, the time it was due and now
  /// (CLOCK_MONOTONIC). Returns true if this tick ended a stall (the first tick after the gap).
  bool tick(std::uint64_t step, std::int64_t due_ns, std::int64_t now_ns) noexcept;

  /// Inside a stall's recovery: from the first tick after the gap until grace_ns after the loop is back on time.
  [[nodiscard]] bool recovering(std::int64_t now_ns) const noexcept;
  /// The last stall (valid if count() > 0).
  [[nodiscard]] const OwnStall& last() const noexcept { return last_; }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::int64_t longest_ns() const noexcept { return longest_ns_; }
  [[nodiscard]] std::int64_t total_ns() const noexcept { return total_ns_; }

  /// How old a sample taken at `since_ns` is in the loop's own running time: now - since, less the part of the last
  /// stall's gap inside it (a sample taken before the stall is as old as the time the loop ran since). Staleness
  /// judged on it counts only the time the loop could have taken a newer sample: an input that died in the stall is
  /// stale as soon after the stall as it would have been without one.
  [[nodiscard]] std::int64_t running_age_ns(std::int64_t since_ns, std::int64_t now_ns) const noexcept {
    std::int64_t age = now_ns - since_ns;
    if (count_ > 0) {
      const std::int64_t a = since_ns > last_.start_ns ? since_ns : last_.start_ns;
      const std::int64_t b = now_ns < last_.end_ns ? now_ns : last_.end_ns;
      age -= b > a ? b - a : 0;
    }
    return age;
  }

  /// Freshness judged on the loop's running time: input i (bit i) is seen if its last sample was taken at
  /// taken_ns[i] != 0 (0: none yet), and fresh if that sample's running_age_ns is at most max_age_ns. An input whose
  /// writer died inside a stall is stale as soon after it as without one; a live one is fresh again at once (the
  /// allocator's wheel states, the plant's silent wheels).
  [[nodiscard]] Freshness freshness(std::span<const std::int64_t> taken_ns, std::int64_t now_ns,
                                    std::int64_t max_age_ns) const noexcept;

  /// An input mask (bit i: input i alive or fresh) with the lapses that are this loop's own put back (OwnLapses,
  /// for a loop that judges one mask).
  [[nodiscard]] std::uint32_t mask_own_lapses(std::uint32_t mask, std::int64_t now_ns) noexcept {
    return lapses_.filter(mask, recovering(now_ns));
  }

  /// {"count", "longest_ms", "total_ms", "stalls": [{"step_before", "step_resumed", "gap_ms", "caught_up_step",
  /// "catch_up_ms", "start_stamp_ns", "end_stamp_ns"}] (the kKept longest, in time order), "kept", "min_gap_ms",
  /// "grace_ms"}. Not for the control path (allocates).
  [[nodiscard]] nlohmann::json json() const;

 private:
  OwnStallConfig cfg_;
  bool have_tick_ = false;
  std::uint64_t prev_step_ = 0;
  std::int64_t prev_ns_ = 0;
  bool catching_up_ = false;
  OwnStall last_{};
  std::uint64_t count_ = 0;
  std::int64_t longest_ns_ = 0;
  std::int64_t total_ns_ = 0;
  std::array<OwnStall, kKept> stalls_{};
  std::size_t n_kept_ = 0;
  std::size_t last_slot_ = kKept;  ///< where the last stall is kept (kKept: not kept)
  OwnLapses lapses_;
};

}  // namespace ev4wd::rt

#include "rt/own_stall.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ev4wd::rt {

namespace {

double to_ms(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-6;
}

}  // namespace

bool OwnStallTracker::tick(std::uint64_t step, std::int64_t due_ns, std::int64_t now_ns) noexcept {
  bool ended = false;
  if (have_tick_ && now_ns - prev_ns_ > cfg_.min_gap_ns) {
    OwnStall s;
    s.step_before = prev_step_;
    s.step_resumed = step;
    s.start_ns = prev_ns_;
    s.end_ns = now_ns;
    last_ = s;
    last_slot_ = kKept;
    if (n_kept_ < kKept) {
      last_slot_ = n_kept_++;
    } else {
      std::size_t shortest = 0;
      for (std::size_t i = 1; i < kKept; ++i) {
        shortest = stalls_[i].gap_ns() < stalls_[shortest].gap_ns() ? i : shortest;
      }
      last_slot_ = stalls_[shortest].gap_ns() < s.gap_ns() ? shortest : kKept;
    }
    if (last_slot_ < kKept) {
      stalls_[last_slot_] = s;
    }
    ++count_;
    longest_ns_ = s.gap_ns() > longest_ns_ ? s.gap_ns() : longest_ns_;
    total_ns_ += s.gap_ns();
    catching_up_ = true;
    ended = true;
  }
  if (catching_up_ && (now_ns - due_ns < cfg_.caught_up_late_ns || now_ns - last_.end_ns > cfg_.max_catch_up_ns)) {
    catching_up_ = false;
    last_.caught_up_step = step;
    last_.caught_up_ns = now_ns;
    if (last_slot_ < kKept) {
      stalls_[last_slot_] = last_;
    }
  }
  have_tick_ = true;
  prev_step_ = step;
  prev_ns_ = now_ns;
  return ended;
}

bool OwnStallTracker::recovering(std::int64_t now_ns) const noexcept {
  return catching_up_ || (count_ > 0 && now_ns - last_.caught_up_ns <= cfg_.grace_ns);
}

Freshness OwnStallTracker::freshness(std::span<const std::int64_t> taken_ns, std::int64_t now_ns,
                                     std::int64_t max_age_ns) const noexcept {
  Freshness f;
  for (std::size_t i = 0; i < taken_ns.size() && i < 32; ++i) {
    if (taken_ns[i] != 0) {
      f.seen |= 1U << i;
      f.fresh |= running_age_ns(taken_ns[i], now_ns) <= max_age_ns ? (1U << i) : 0U;
    }
  }
  return f;
}

nlohmann::json OwnStallTracker::json() const {
  std::vector<OwnStall> kept(stalls_.begin(), stalls_.begin() + static_cast<std::ptrdiff_t>(n_kept_));
  std::sort(kept.begin(), kept.end(), [](const OwnStall& a, const OwnStall& b) { return a.start_ns < b.start_ns; });
  nlohmann::json stalls = nlohmann::json::array();
  for (const OwnStall& s : kept) {
    stalls.push_back(
        {{"step_before", s.step_before},
         {"step_resumed", s.step_resumed},
         {"gap_ms", to_ms(s.gap_ns())},
         {"caught_up_step", s.caught_up_ns != 0 ? nlohmann::json(s.caught_up_step) : nlohmann::json()},
         {"catch_up_ms", s.caught_up_ns != 0 ? nlohmann::json(to_ms(s.caught_up_ns - s.end_ns)) : nlohmann::json()},
         {"start_stamp_ns", s.start_ns},
         {"end_stamp_ns", s.end_ns}});
  }
  return {{"count", count_},
          {"longest_ms", to_ms(longest_ns_)},
          {"total_ms", to_ms(total_ns_)},
          {"stalls", stalls},
          {"kept", "the longest " + std::to_string(kKept)},
          {"min_gap_ms", to_ms(cfg_.min_gap_ns)},
          {"grace_ms", to_ms(cfg_.grace_ns)}};
}

}  // namespace ev4wd::rt

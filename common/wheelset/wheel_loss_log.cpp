#include "wheelset/wheel_loss_log.hpp"

#include <spdlog/spdlog.h>

#include <bit>
#include <string>

namespace ev4wd {

using svc::wheel_list;

void WheelLossLog::tick(std::uint64_t k, int64_t now, std::uint32_t live, std::uint32_t allocated) {
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::uint32_t bit = 1U << w;
    Wheel& x = wheels_[w];
    if ((prev_live_ & bit) != 0 && (live & bit) == 0) {
      ++x.losses;
      x.lost_step = k;
      x.lost_ns = now;
      if (x.n_loss_events < x.loss_events.size()) {
        x.loss_events[x.n_loss_events++] = Stamp{k, now};
      }
      if (own_stall_over_) {
        spdlog::warn(
            "wheel {} lost at step {} (WheelState writer's liveliness expired, and still not back {} ticks after "
            "this process's own stall): allocating over {}",
            kWheelNames[w], k, own_stall_over_ticks_, wheel_list(allocated));
      } else {
        spdlog::warn("wheel {} lost at step {} (WheelState writer's liveliness expired): allocating over {}",
                     kWheelNames[w], k, wheel_list(allocated));
      }
    } else if ((prev_live_ & bit) == 0 && (live & bit) != 0) {
      spdlog::warn("wheel {} alive again at step {}", kWheelNames[w], k);
    }
    if ((prev_allocated_ & bit) != 0 && (allocated & bit) == 0) {
      ++x.exclusions;
      x.excluded_since_step = k;
      x.excluded_since_ns = now;
      if (x.n_exclusion_events < x.exclusion_events.size()) {
        x.exclusion_events[x.n_exclusion_events++] = Stamp{k, now};
      }
    }
    x.ticks_excluded += (allocated & bit) == 0 ? 1U : 0U;
  }
  ++ticks_by_count_[static_cast<std::size_t>(std::popcount(allocated & 0xFU))];
  prev_live_ = live;
  prev_allocated_ = allocated;
  own_stall_over_ = false;
  ++ticks_;
}

void WheelLossLog::readmitted(std::size_t w, std::uint64_t k, int64_t now) {
  Wheel& x = wheels_[w];
  ++x.readmissions;
  if (x.n_events < x.events.size()) {
    x.events[x.n_events++] = Event{x.excluded_since_step, x.excluded_since_ns, k, now};
  }
  spdlog::warn("wheel {} taken back into the allocation at step {} (excluded since step {}): ramping its share",
               kWheelNames[w], k, x.excluded_since_step);
}

void WheelLossLog::own_stall_began(const rt::OwnStall& s) {
  own_kept_ = 0;
  own_logged_ = own_log_.log(s,
                             "; what its wheels' liveliness and states did inside it is its own: the wheels "
                             "allocated before it stay allocated unless still lost after it");
}

void WheelLossLog::own_stall_tick(std::uint64_t k, bool recovering, std::uint32_t kept, const rt::OwnStall& s) {
  own_kept_ |= kept;
  for (std::size_t w = 0; w < kWheels; ++w) {
    own_kept_ticks_[w] += ((kept >> w) & 1U) != 0 ? 1U : 0U;
  }
  if (was_recovering_ && !recovering && own_logged_) {
    spdlog::warn(
        "own stall over at step {} (caught up at step {}, {:.1f} ms after it resumed): wheels whose liveliness or "
        "states lapsed inside it, kept allocated: {}",
        k, s.caught_up_step, static_cast<double>(s.caught_up_ns - s.end_ns) * 1e-6, wheel_list(own_kept_));
    own_stall_over_ = true;
    own_stall_over_ticks_ = k - s.step_resumed;
  }
  was_recovering_ = recovering;
}

nlohmann::json WheelLossLog::json() const {
  nlohmann::json j;
  j["ticks"] = ticks_;
  j["stall_ticks"] = stall_ticks_;
  for (std::size_t n = 0; n <= kWheels; ++n) {
    j["ticks_by_wheels_allocated"][std::to_string(n)] = ticks_by_count_[n];
  }
  for (std::size_t w = 0; w < kWheels; ++w) {
    const Wheel& x = wheels_[w];
    const std::uint32_t bit = 1U << w;
    nlohmann::json e = {{"liveliness_losses", x.losses},
                        {"alive_at_end", (prev_live_ & bit) != 0},
                        {"exclusions", x.exclusions},
                        {"ticks_excluded", x.ticks_excluded},
                        {"allocated_at_end", (prev_allocated_ & bit) != 0},
                        {"own_stall_ticks_kept", own_kept_ticks_[w]}};
    if (x.losses > 0) {
      e["lost_step"] = x.lost_step;
      e["lost_stamp_ns"] = x.lost_ns;
    }
    if (x.exclusions > 0) {
      e["excluded_since_step"] = x.excluded_since_step;
      e["excluded_since_stamp_ns"] = x.excluded_since_ns;
    }
    e["readmissions"] = x.readmissions;
    e["rejoins"] = nlohmann::json::array();
    for (std::size_t i = 0; i < x.n_events; ++i) {
      const Event& v = x.events[i];
      e["rejoins"].push_back({{"excluded_step", v.excluded_step},
                              {"excluded_stamp_ns", v.excluded_ns},
                              {"readmitted_step", v.readmitted_step},
                              {"readmitted_stamp_ns", v.readmitted_ns}});
    }
    // every loss and exclusion (the first kEvents of each), for fault campaigns (ev4wd-chaos report)
    e["loss_events"] = nlohmann::json::array();
    for (std::size_t i = 0; i < x.n_loss_events; ++i) {
      e["loss_events"].push_back({{"step", x.loss_events[i].step}, {"stamp_ns", x.loss_events[i].ns}});
    }
    e["exclusion_events"] = nlohmann::json::array();
    for (std::size_t i = 0; i < x.n_exclusion_events; ++i) {
      e["exclusion_events"].push_back({{"step", x.exclusion_events[i].step}, {"stamp_ns", x.exclusion_events[i].ns}});
    }
    j["wheels"][std::string(kWheelNames[w])] = e;
  }
  return j;
}

}  // namespace ev4wd

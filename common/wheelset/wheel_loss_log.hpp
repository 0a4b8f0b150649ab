// Real time: the log of which wheels were lost or left out of the allocation, and when. Per wheel, when its
// liveliness was lost (WriterMonitor: the process is gone or hung, ~one 50 ms lease after the fact) and when it was
// left out of the allocation (not alive, or no fresh WheelState for 5 periods: usually a few ms after the fact; not
// when every live wheel is stale at once, which is a stall of the allocator or the machine: then the previous set is
// kept); its readmissions; how many ticks allocated over 4, 3, ... wheels. Fixed size in the loop (a log line on a
// liveliness change only); JSON at the end (the launcher merges it into summary.json; ev4wd-chaos reads its events).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/types.hpp"
#include "rt/own_stall.hpp"
#include "runtime/shell.hpp"

namespace ev4wd {

class WheelLossLog {
 public:
  /// Every tick k (at `now`, CLOCK_MONOTONIC): the wheels alive (`live`) and those allocated over (`allocated`).
  void tick(std::uint64_t k, int64_t now, std::uint32_t live, std::uint32_t allocated);

  /// Wheel w was taken back into the allocation at step k (after a loss or an exclusion: a restarted wheel).
  void readmitted(std::size_t w, std::uint64_t k, int64_t now);

  /// The first tick after a stall of this process (rt::OwnStallTracker): said in the log, with its steps.
  void own_stall_began(const rt::OwnStall& s);
  /// Every tick: `kept`, the wheels allocated only because their lapse is this process's own; at the end of the
  /// recovery of a stall that was logged, which wheels that was (the liveliness losses after it: tick()).
  void own_stall_tick(std::uint64_t k, bool recovering, std::uint32_t kept, const rt::OwnStall& s);

  /// A tick in which every live wheel was stale at once (a stall of this process or the machine): the previous
  /// tick's wheel set was kept.
  void stalled() { ++stall_ticks_; }
  [[nodiscard]] std::uint64_t stall_ticks() const { return stall_ticks_; }

  /// The whole log (docs/summary-json.md, "wheel_losses"): allocates; at the end of the run.
  [[nodiscard]] nlohmann::json json() const;

  /// The first kEvents losses, exclusions and rejoins of each wheel are recorded with their steps and stamps.
  static constexpr std::size_t kEvents = 512;

 private:
  struct Event {
    std::uint64_t excluded_step = 0;
    int64_t excluded_ns = 0;
    std::uint64_t readmitted_step = 0;
    int64_t readmitted_ns = 0;
  };
  struct Stamp {
    std::uint64_t step = 0;
    int64_t ns = 0;
  };
  struct Wheel {
    std::array<Stamp, kEvents> loss_events{};  // fixed size: recorded in the loop
    std::size_t n_loss_events = 0;
    std::array<Stamp, kEvents> exclusion_events{};
    std::size_t n_exclusion_events = 0;
    std::uint64_t readmissions = 0;
    std::array<Event, kEvents> events{};  // the first kEvents rejoins (fixed size: recorded in the loop)
    std::size_t n_events = 0;
    std::uint64_t losses = 0;
    std::uint64_t lost_step = 0;  // the last loss
    int64_t lost_ns = 0;
    std::uint64_t exclusions = 0;
    std::uint64_t excluded_since_step = 0;  // the start of the last exclusion
    int64_t excluded_since_ns = 0;
    std::uint64_t ticks_excluded = 0;
  };
  PerWheel<Wheel> wheels_{};
  std::uint64_t stall_ticks_ = 0;
  std::uint32_t own_kept_ = 0;  ///< wheels kept through the present (or last) own stall
  bool was_recovering_ = false;
  bool own_logged_ = false;
  svc::OwnStallLog own_log_;
  bool own_stall_over_ = false;  ///< this tick ended a recovery (a loss now is a wheel lost inside the stall)
  std::uint64_t own_stall_over_ticks_ = 0;
  PerWheel<std::uint64_t> own_kept_ticks_{};
  std::array<std::uint64_t, kWheels + 1> ticks_by_count_{};
  std::uint32_t prev_live_ = 0xFU;  // the run starts with every wheel alive (the start barrier)
  std::uint32_t prev_allocated_ = 0xFU;
  std::uint64_t ticks_ = 0;
};

}  // namespace ev4wd

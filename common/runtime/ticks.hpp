// A real-time loop's ticks: the run's periodic timer (the common epoch of RUN_START, the run's period, this
// service's phase), each wake-up's lateness booked (the loop budget's wake_late hop) and the wake-ups more than a
// period late counted; and the loop's check, every 128 ticks, whether the run is to stop. Every stepping service's
// real-time loop starts its tick here. No allocation.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "dds/topics.hpp"
#include "rt/latency_histogram.hpp"
#include "runtime/options.hpp"
#include "runtime/realtime.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::svc {

/// The timer of a run that started with `start` (RunControl RUN_START: the epoch), steps of `ts_s`, and the phase
/// of this service (o.phase_us).
[[nodiscard]] inline PeriodicTimer run_timer(const ev4wd_RunControl& start, double ts_s, const ServiceOptions& o) {
  return PeriodicTimer(start.stamp_ns, static_cast<std::int64_t>(std::llround(ts_s * 1e9)),
                       static_cast<std::int64_t>(o.phase_us * 1e3));
}

class LoopTicks {
 public:
  /// `wake_late`: the service's histogram of how late each wake-up was (it must outlive the real-time report).
  LoopTicks(const ev4wd_RunControl& start, double ts_s, const ServiceOptions& o, rt::LatencyHistogram& wake_late)
      : timer_(run_timer(start, ts_s, o)), wake_late_(wake_late) {}

  [[nodiscard]] const PeriodicTimer& timer() const { return timer_; }
  /// Sleeps until tick k is due, books how late it woke and counts it if that was more than one period.
  void sleep_until(std::uint64_t k) {
    const std::int64_t late_ns = timer_.sleep_until_tick(k);
    wake_late_.add_ns(late_ns);
    late_ticks_ += late_ns > timer_.period_ns() ? 1U : 0U;
  }
  /// The loop's first tick: 0, or, for a process that starts while the run goes on (a restart), the run's current
  /// step (at most `steps`) instead of racing through the ticks it missed; a join is said in every ServiceStatus and
  /// logged.
  [[nodiscard]] std::uint64_t join(std::uint64_t steps, ServiceShell& shell) const {
    const std::uint64_t k0 = std::min(timer_.next_tick(now_ns()), steps);
    if (k0 > 0) {
      shell.set_joined_at_step(k0);
      spdlog::warn("joined the real-time run in progress at step {}", k0);
    }
    return k0;
  }
  /// Wake-ups more than one period late.
  [[nodiscard]] std::uint64_t late_ticks() const { return late_ticks_; }

 private:
  PeriodicTimer timer_;
  rt::LatencyHistogram& wake_late_;
  std::uint64_t late_ticks_ = 0;
};

/// At tick k of a real-time loop: every 128 ticks (a check cheap enough for the loop), whether a signal or RUN_STOP
/// asks the run to stop (ServiceShell::stop_requested).
[[nodiscard]] inline bool stop_due(std::uint64_t k, ServiceShell& shell) {
  return (k & 127U) == 0 && shell.stop_requested();
}

}  // namespace ev4wd::svc

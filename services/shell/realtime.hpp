// Real-time clock helpers: SCHED_FIFO and CPU affinity when permitted (unprivileged otherwise), an absolute
// periodic timer on CLOCK_MONOTONIC shared by every service (same epoch from RUN_START), and latency statistics.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "shell/options.hpp"

namespace ev4wd::svc {

/// Applies SCHED_FIFO (o.rt_priority > 0) and affinity (o.cpu >= 0) to the calling thread; logs what was
/// granted and what was refused. Never fails the service.
void apply_realtime(const ServiceOptions& o);

/// Tick k is due at epoch_ns + k * period_ns + phase_ns.
class PeriodicTimer {
 public:
  PeriodicTimer(int64_t epoch_ns, int64_t period_ns, int64_t phase_ns)
      : epoch_ns_(epoch_ns), period_ns_(period_ns), phase_ns_(phase_ns) {}
  /// Sleeps until tick k is due; returns how late the wake-up was (ns).
  int64_t sleep_until_tick(std::uint64_t k) const;
  [[nodiscard]] int64_t due_ns(std::uint64_t k) const {
    return epoch_ns_ + static_cast<int64_t>(k) * period_ns_ + phase_ns_;
  }
  [[nodiscard]] int64_t period_ns() const { return period_ns_; }
  /// The first tick not yet due at `t_ns` (0 up to the first tick): where a process that starts while the run is
  /// going on (a restart) joins it, instead of racing through the ticks it missed.
  [[nodiscard]] std::uint64_t next_tick(int64_t t_ns) const {
    const int64_t since = t_ns - epoch_ns_ - phase_ns_;
    return since <= 0 ? 0U : static_cast<std::uint64_t>(since / period_ns_) + 1U;
  }

 private:
  int64_t epoch_ns_;
  int64_t period_ns_;
  int64_t phase_ns_;
};

/// Samples reserved up front (no allocation in the loop while below capacity; further samples are counted only).
class LatencyStats {
 public:
  explicit LatencyStats(std::size_t capacity) { samples_.reserve(capacity); }
  void add(double us) {
    ++count_;
    if (samples_.size() < samples_.capacity()) {
      samples_.push_back(us);
    }
  }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  /// "p50 / p99 / max" etc. (sorts a copy; at exit).
  struct Summary {
    std::uint64_t n = 0;
    double p50 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0, mean = 0.0;
  };
  [[nodiscard]] Summary summary() const;

 private:
  std::vector<double> samples_;
  std::uint64_t count_ = 0;
};

}  // namespace ev4wd::svc

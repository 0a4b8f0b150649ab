// Real-time clock helpers: SCHED_FIFO, CPU affinity and locked memory when permitted (unprivileged otherwise), an
// absolute periodic timer on CLOCK_MONOTONIC shared by every service (same epoch from RUN_START), latency
// statistics, and the per-service real-time report (what scheduling was asked and granted, page faults and context
// switches of the run, the service's part of the loop budget) that the launcher merges into summary.json.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rt/latency_histogram.hpp"
#include "rt/own_stall.hpp"
#include "runtime/options.hpp"

namespace ev4wd::svc {

/// What apply_realtime asked for and what it got; a refusal is recorded (and logged), never a failure.
struct RealtimeGrant {
  int priority_asked = 0;  ///< SCHED_FIFO priority asked (0: none, SCHED_OTHER)
  bool fifo_granted = false;
  std::string fifo_error;
  int cpu_asked = -1;
  bool cpu_granted = false;
  std::string cpu_error;
  bool memory_lock_asked = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE): with --rt-priority
  bool memory_locked = false;
  std::string memory_lock_error;
  std::size_t prefaulted_stack_bytes = 0;  ///< of the calling thread's stack, touched after the lock
  std::size_t prefaulted_heap_bytes = 0;   ///< heap grown, touched and kept (main arena) after the lock
  /// Cyclone DDS threads of this process raised to SCHED_FIFO (--dds-rt-priority): one entry per thread found.
  struct DdsThread {
    std::string name;
    int tid = 0;
    int priority_asked = 0;
    bool granted = false;
    std::string error;
  };
  int dds_priority_asked = 0;
  std::vector<std::string> dds_threads_asked;  ///< the names asked for (o.dds_rt_threads)
  std::vector<DdsThread> dds_threads;
};

/// Applies SCHED_FIFO (o.rt_priority > 0) and affinity (o.cpu >= 0) to the calling thread and, with a priority,
/// pre-faults kPrefaultStackBytes of its stack; gives Cyclone DDS's threads named in o.dds_rt_threads (this
/// process's, found by name) SCHED_FIFO at o.dds_rt_priority (default o.rt_priority). `memory`: what lock_memory
/// did before the start barrier. Logs and returns what was granted and what was refused. Never fails the service.
RealtimeGrant apply_realtime(const ServiceOptions& o, RealtimeGrant memory);

/// The memory part of apply_realtime, done before the start barrier (locking and pre-faulting take tens of ms,
/// which after RUN_START would make the service join its own run late): with o.rt_priority > 0, mlockall (current
/// and future), no heap trimming, kPrefaultHeapBytes of heap pre-faulted. Its result goes to apply_realtime.
RealtimeGrant lock_memory(const ServiceOptions& o);

/// With o.rt_priority > 0: one malloc arena for the whole process (M_ARENA_MAX 1), set before the first thread
/// exists, so that the heap lock_memory pre-faults serves every thread, the loop's own allocations (the serdata of
/// the samples it writes) included. With glibc's per-thread arenas, a thread that once met a locked arena moved to
/// an arena of its own, which then grew a page at a time inside the loop (mprotect, a fault each: 2,000-3,600 per
/// run in the plant's loop and one random wheel's, docs/services.md "Loop budget").
void use_one_heap(const ServiceOptions& o);
inline constexpr std::size_t kPrefaultStackBytes = 256 * 1024;
inline constexpr std::size_t kPrefaultHeapBytes = 32 * 1024 * 1024;

/// getrusage counters (one process or one thread).
struct ResourceUsage {
  std::int64_t minor_faults = 0;
  std::int64_t major_faults = 0;
  std::int64_t involuntary_switches = 0;
  std::int64_t voluntary_switches = 0;
  static ResourceUsage process();
  static ResourceUsage thread();  ///< the calling thread
  ResourceUsage operator-(const ResourceUsage& start) const {
    return {minor_faults - start.minor_faults, major_faults - start.major_faults,
            involuntary_switches - start.involuntary_switches, voluntary_switches - start.voluntary_switches};
  }
};
nlohmann::json to_json(const ResourceUsage& u);

/// A service's run from the real-time report's point of view: the grant, the usage at the start of the loop and at
/// its end (process and the loop's thread), and the service's loop-budget histograms (named; may be none).
class RealtimeReport {
 public:
  /// At the start of the loop, on the loop's thread, after apply_realtime.
  void start(const RealtimeGrant& grant);
  /// At the end of the loop, on the loop's thread.
  void stop();
  /// A loop-budget hop this service measures (the histogram must outlive write()).
  void add_hop(std::string name, const rt::LatencyHistogram* h) { hops_.emplace_back(std::move(name), h); }
  /// A count the budget carries beside the hops (e.g. ticks the allocator stopped waiting for its inputs).
  void add_count(std::string name, std::uint64_t n) { counts_[std::move(name)] = n; }
  /// The service's own stalls (the tracker must outlive write()): written as "own_stalls".
  void set_own_stalls(const rt::OwnStallTracker* t) { own_stalls_ = t; }
  /// {"service", "scheduling": {asked, granted, refused, prefaulted_stack_bytes, threads}, "resources": {loop,
  /// loop_thread, before_loop}, "loop_budget": {hop: histogram (with buckets)}, "counts", "own_stalls" (if a
  /// tracker was set: rt::OwnStallTracker::json)} to `path` (nothing if empty).
  void write(const std::string& path, const std::string& service) const;

 private:
  RealtimeGrant grant_;
  ResourceUsage process_start_, thread_start_, process_run_, thread_run_;
  bool stopped_ = false;
  std::vector<std::pair<std::string, const rt::LatencyHistogram*>> hops_;
  nlohmann::json counts_ = nlohmann::json::object();
  const rt::OwnStallTracker* own_stalls_ = nullptr;
};

/// The own-stall tracker's settings for a loop of period `period_ns`: a gap of more than 10 periods is a stall;
/// lapses count as the loop's own while it catches up (until a tick is less than 2 periods late, at most 50
/// periods) and for 20 periods after (docs/faults.md, "A service's own stall").
rt::OwnStallConfig own_stall_config(std::int64_t period_ns);

/// Every thread of this process (the service's own and Cyclone DDS's: recv, recvUC, dq.user, tev, gc, ...) with
/// the scheduling policy and priority the kernel has for it now: [{"name", "tid", "policy", "priority"}, ...];
/// a thread apply_realtime raised also carries "asked": {"policy", "priority"} and, if refused, "refused".
nlohmann::json thread_scheduling(const RealtimeGrant& grant);
/// "SCHED_OTHER", "SCHED_FIFO", "SCHED_RR", "SCHED_BATCH", "SCHED_IDLE" or "policy N".
std::string policy_name(int policy);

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

/// Latency samples in a fixed-size histogram (rt::LatencyHistogram: no allocation, any run length; quantiles to
/// the microsecond below 1 ms).
class LatencyStats {
 public:
  void add(double us) { h_.add_us(us); }
  [[nodiscard]] std::uint64_t count() const { return h_.count(); }
  using Summary = rt::LatencyHistogram::Summary;
  [[nodiscard]] Summary summary() const { return h_.summary(); }
  [[nodiscard]] const rt::LatencyHistogram& histogram() const { return h_; }

 private:
  rt::LatencyHistogram h_;
};

}  // namespace ev4wd::svc

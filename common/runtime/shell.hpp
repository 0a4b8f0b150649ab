// The part of every service that is not its component: the DDS participant, the run protocol (ServiceStatus as
// the discovery barrier and health view, RunControl from the launcher), clean shutdown, and small helpers for
// the adapters (rate-limited logging of dropped inputs, validation; the IDL <-> component conversions are
// runtime/convert.hpp).
#pragma once

#include <spdlog/spdlog.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <ctime>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "dds/all.hpp"
#include "model/vehicle.hpp"
#include "runtime/convert.hpp"
#include "runtime/options.hpp"
#include "runtime/realtime.hpp"
#include "sim/stages.hpp"

namespace ev4wd::svc {

[[nodiscard]] inline int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// Logs at most once per second, counting what it suppressed (bad inputs must not flood the log).
class RateLimitedLog {
 public:
  template <typename... Args>
  void warn(fmt::format_string<Args...> f, Args&&... args) {
    const int64_t t = now_ns();
    if (t - last_ns_ < 1'000'000'000) {
      ++suppressed_;
      return;
    }
    last_ns_ = t;
    if (suppressed_ > 0) {
      spdlog::warn("({} similar messages suppressed)", suppressed_);
      suppressed_ = 0;
    }
    spdlog::warn(f, std::forward<Args>(args)...);
  }

 private:
  int64_t last_ns_ = -2'000'000'000;
  std::uint64_t suppressed_ = 0;
};

/// The log of a service's own stalls (rt::OwnStallTracker): one of 30 ms or longer is always logged; shorter ones,
/// ordinary on a loaded machine, at most once per second (the rest counted).
class OwnStallLog {
 public:
  static constexpr int64_t kAlwaysNs = 30'000'000;
  /// `what`: what the service does about it. Returns true if the stall was logged.
  bool log(const rt::OwnStall& s, std::string_view what) {
    const double ms = static_cast<double>(s.gap_ns()) * 1e-6;
    if (s.gap_ns() >= kAlwaysNs) {
      spdlog::warn("own stall: this process did not run for {:.1f} ms (steps {} to {}){}", ms, s.step_before,
                   s.step_resumed, what);
      return true;
    }
    short_.warn("own stall: this process did not run for {:.1f} ms (steps {} to {}){}", ms, s.step_before,
                s.step_resumed, what);
    return false;
  }

 private:
  RateLimitedLog short_;
};

/// The name of a ServiceStatus role: "plant", "motion", "allocator", "wheel", "tool" ("role N" if unknown).
std::string role_name(ev4wd_ServiceRole role);

/// The DDS Security identity (deploy/security/make-pki role) of a service: "plant", "motion", "allocator",
/// "recorder" (the tool role), "wheel-fl" for a process hosting one wheel, "wheels" for one hosting several.
std::string security_identity(ev4wd_ServiceRole role, const std::vector<std::uint16_t>& indices);

class ServiceShell {
 public:
  /// `indices`: the ServiceStatus instances this process answers for (a process hosting wheels fl and rr: {0, 3}).
  ServiceShell(std::string name, ev4wd_ServiceRole role, std::vector<std::uint16_t> indices, const ServiceOptions& o);

  [[nodiscard]] dds::Participant& participant() { return participant_; }
  [[nodiscard]] dds::Clock clock() const { return clock_; }
  [[nodiscard]] const std::string& name() const { return name_; }

  void publish(ev4wd_ServiceState state, std::uint64_t last_step_done, std::uint32_t fault_code = 0);
  /// The periodic "still running" report: the state already published (RUNNING, FAULT or DONE: a heartbeat never
  /// turns a fault or the end back into RUNNING) with `last_step_done` and what the service waits for.
  void heartbeat(std::uint64_t last_step_done, std::uint32_t waiting_for = 0);
  /// This process joined a run in progress at step k (a restarted service): said in every ServiceStatus.
  void set_joined_at_step(std::uint64_t k) { joined_at_step_ = k; }

  /// Publishes STARTING, waits until `matched()` (every expected peer endpoint discovered), publishes READY, then
  /// waits for RUN_START. While discovery is incomplete, logs every 5 s what `pending()` (if given) says is
  /// missing. Returns false on a signal or after `timeout_s`.
  bool wait_for_start(const std::function<bool()>& matched, ev4wd_RunControl& start, double timeout_s = 120.0,
                      const std::function<std::string()>& pending = {});

  /// After the run: returns on SIGINT / SIGTERM, or once the launcher that started the run is gone (its RunControl
  /// writer unmatched for 1 s): a process started outside the launcher (a restart by hand or by systemd) never
  /// outlives the run. Peers may still need this process's samples acknowledged until then.
  void stay_until_released();

  /// Sleeps in slices until `done()` holds, a signal arrives or the launcher sends RUN_STOP (the heartbeat is a
  /// Heartbeat's thread). Returns true if `done()` held.
  bool wait_until(const std::function<bool()>& done);

  /// True after a signal or RUN_STOP.
  [[nodiscard]] bool stop_requested();

 private:
  bool poll_run_control(ev4wd_RunControl* out);

  std::string name_;
  ev4wd_ServiceRole role_;
  std::vector<std::uint16_t> indices_;
  dds::Clock clock_;
  dds::Participant participant_;
  dds::Topic<ev4wd_ServiceStatus> status_topic_;
  dds::Topic<ev4wd_RunControl> run_topic_;
  dds::Writer<ev4wd_ServiceStatus> status_writer_;
  dds::Reader<ev4wd_RunControl> run_reader_;
  std::uint64_t run_id_ = 0;
  /// caller holds publish_mutex_: one ServiceStatus per hosted index with the state, step and fault held now.
  void write_statuses(std::uint32_t waiting_for);
  std::mutex publish_mutex_;  // publish() runs on the main thread, the heartbeat thread and listener threads
  std::atomic<ev4wd_ServiceState> state_{ev4wd_SERVICE_STARTING};
  std::atomic<std::uint32_t> fault_code_{0};
  std::atomic<std::uint64_t> last_step_{0};
  std::atomic<std::uint64_t> joined_at_step_{0};
  bool stop_ = false;
  bool run_writer_seen_ = false;
  std::uint64_t foreign_run_control_ = 0;
  RateLimitedLog log_;
};

/// What a service still waits for before it can act on its next lockstep step (ServiceStatus.waiting_for): one bit
/// per input stream; the launcher's progress watchdog names them when a lockstep run stops making progress.
namespace waiting {
inline constexpr std::uint32_t kVehicleState = 1U << 0;
inline constexpr std::uint32_t kMotionDemand = 1U << 1;
inline constexpr std::uint32_t kAllocatorStatus = 1U << 2;
inline constexpr std::uint32_t kPlantStep = 1U << 3;
inline constexpr std::uint32_t kWheelCommand = 1U << 4;  ///< own wheels' commands (wheel service)
inline constexpr std::uint32_t kWheelState0 = 1U << 8;   ///< WheelState of wheel w: kWheelState0 << w
/// "VehicleState, WheelState rl" (allocates; not for the loop).
std::string describe(std::uint32_t mask);
}  // namespace waiting

/// Publishes ServiceStatus every `period` from its own thread while a run goes on: the launcher sees a killed or
/// hung (SIGSTOP, deadlocked loop) service within a few periods, and how far it got. The callbacks may take the
/// service's mutex (a loop stuck holding it stops the heartbeat too, which is the point).
class Heartbeat {
 public:
  Heartbeat(ServiceShell& shell, std::function<std::uint64_t()> step, std::function<std::uint32_t()> waiting_for,
            std::chrono::milliseconds period = std::chrono::milliseconds(50));
  ~Heartbeat() { stop(); }
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;
  Heartbeat(Heartbeat&&) = delete;
  Heartbeat& operator=(Heartbeat&&) = delete;
  /// Joins the thread; no heartbeat after it returns (call before publishing the final state).
  void stop();

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

/// Writer QoS for per-step topics that the recorder must receive without loss: the table's row with a deep
/// writer history (a recorder lagging by fewer than this many steps loses nothing; beyond it, the gap is
/// detected by step number and reported).
dds::QosSpec recorded_writer_spec(dds::TopicKind kind, dds::Clock clock);
inline constexpr int32_t kRecordedWriterDepth = 2000;

/// Per-wheel command topics ("send each wheel only its own command", docs/dds.md).
std::string wheel_command_topic_name(std::size_t wheel);
std::string wheel_identity(std::size_t wheel);
/// The wheels a writer identity names (bit w: wheel w): "wheel=fl" -> 0b0001, "wheel=fl,fr,rl,rr" -> 0b1111; 0 for
/// any other identity. No allocation.
std::uint32_t wheels_in_identity(std::string_view identity);

/// Which wheels have an alive WheelState writer, from a WriterMonitor on a WheelState reader (bit w: wheel w). A
/// writer's identity is "wheel=fl" or, for a process hosting several wheels with one writer, "wheel=fl,fr,rl,rr".
/// Recomputed only when the monitor reports a change; no allocation. Not thread-safe: one caller at a time.
class WheelLiveliness {
 public:
  explicit WheelLiveliness(const dds::WriterMonitor& monitor) : monitor_(monitor) {}
  [[nodiscard]] std::uint32_t mask() const;

 private:
  const dds::WriterMonitor& monitor_;
  mutable std::array<dds::WriterInfo, dds::WriterMonitor::kMaxWriters> snapshot_{};
  mutable std::uint64_t generation_ = ~0ULL;
  mutable std::uint32_t mask_ = 0;
};

/// "fl,rr" for the wheels whose bit is set in `mask` ("none" for none). Not for the control path (allocates).
std::string wheel_list(std::uint32_t mask);

enum class RunOutcome { kNotStarted, kStopped, kComplete };

/// The run protocol every stepping service shares: wait at the start barrier, announce RUNNING, then run the
/// service's lockstep loop (listener-driven; heartbeat while waiting) or its real-time loop. `Service` provides
/// matched(), start_lockstep(), done(), step(), stop_listening() and run_realtime(const ev4wd_RunControl&,
/// RealtimeReport&) (which calls report.stop() after its last tick and may add its loop-budget hops to it).
/// A service may also provide `waiting()` (the ServiceStatus.waiting_for bits of its next lockstep step) and
/// `pending()` (what discovery still lacks, for the start-up log).
template <typename Service>
RunOutcome run_steps(ServiceShell& shell, Service& service, const ServiceOptions& o) {
  ev4wd_RunControl start{};
  const RealtimeGrant memory = lockstep(o) ? RealtimeGrant{} : lock_memory(o);
  std::function<std::string()> pending;
  if constexpr (requires { service.pending(); }) {
    pending = [&] { return service.pending(); };
  }
  if (!shell.wait_for_start([&] { return service.matched(); }, start, 120.0, pending)) {
    return RunOutcome::kNotStarted;
  }
  shell.publish(ev4wd_SERVICE_RUNNING, 0);
  bool complete = false;
  {
    Heartbeat beat(
        shell, [&] { return service.step(); },
        [&]() -> std::uint32_t {
          if constexpr (requires { service.waiting(); }) {
            return lockstep(o) ? service.waiting() : 0U;
          } else {
            return 0U;
          }
        });
    if (lockstep(o)) {
      service.start_lockstep();
      complete = shell.wait_until([&] { return service.done(); });
      service.stop_listening();
    } else {
      // The loop's thread gets its real-time class here (after the heartbeat thread was started: that one stays
      // SCHED_OTHER); the service registers its loop-budget histograms, starts the report at its first tick and
      // stops it after its last (resources: the loop's page faults and context switches).
      RealtimeReport report;
      report.start(apply_realtime(o, memory));
      service.run_realtime(start, report);
      complete = service.done();
      report.write(o.rt_report_file, shell.name());
    }
  }
  return complete ? RunOutcome::kComplete : RunOutcome::kStopped;
}

/// The end of a stepping service's run: one that never started exits at once (0 if it was asked to stop, 1 if
/// the start barrier failed); otherwise it publishes FAULT (`fault`), DONE (complete) or RUNNING (stopped early)
/// with its last step, logs how far it got, and stays until SIGINT / SIGTERM. Returns the exit code.
int finish_run(ServiceShell& shell, RunOutcome run, std::uint64_t step, std::uint64_t rejected_inputs,
               bool fault = false);

/// Selects the process's DDS transport from --transport (before the first participant) and logs the outcome: shm,
/// or udp with a warning saying why shm was refused (no RouDi, DDS Security).
void select_transport(const ServiceOptions& o);

/// A service's main after option parsing: logging to `name`, the shutdown signal, and `body` (which sets the
/// service up and runs it, returning the exit code); anything the setup throws is logged as one error line and
/// gives exit code 1.
template <typename Body>
int serve(const std::string& name, const ServiceOptions& o, Body body) {
  use_one_heap(o);
  setup_logging(name, o);
  dds::route_cyclone_log();
  dds::ShutdownSignal shutdown;
  int rc = 1;
  try {
    select_transport(o);
    rc = body();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
  const dds::CycloneLogCounts c = dds::cyclone_log_counts();
  if (c.messages > 0) {
    spdlog::warn("Cyclone DDS logged {} messages ({} suppressed by the rate limit)", c.messages, c.suppressed);
  }
  return rc;
}

/// Validation of received samples: every double finite, indices in range.
bool valid(const ev4wd_VehicleState& s);
bool valid(const ev4wd_MotionDemand& s);
bool valid(const ev4wd_WheelState& s);
bool valid(const ev4wd_WheelCommand& s);
bool valid(const ev4wd_AllocatorStatus& s);
bool valid(const ev4wd_PlantStep& s);

}  // namespace ev4wd::svc

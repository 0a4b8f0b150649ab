// The part of every service that is not its component: the DDS participant, the run protocol (ServiceStatus as
// the discovery barrier and health view, RunControl from the launcher), clean shutdown, and small helpers for
// the adapters (rate-limited logging of dropped inputs, IDL <-> component conversions, validation).
#pragma once

#include <spdlog/spdlog.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include "dds/all.hpp"
#include "model/vehicle.hpp"
#include "shell/options.hpp"

namespace ev4wd::svc {

[[nodiscard]] inline int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class ServiceShell {
 public:
  /// `indices`: the ServiceStatus instances this process answers for (a process hosting wheels fl and rr: {0, 3}).
  ServiceShell(std::string name, ev4wd_ServiceRole role, std::vector<std::uint16_t> indices, const ServiceOptions& o);

  [[nodiscard]] dds::Participant& participant() { return participant_; }
  [[nodiscard]] dds::Clock clock() const { return clock_; }
  [[nodiscard]] const std::string& name() const { return name_; }

  void publish(ev4wd_ServiceState state, std::uint64_t last_step_done, std::uint32_t fault_code = 0);
  /// The periodic "still running" report: RUNNING at `last_step_done`, or the FAULT already published again (a
  /// fault stays visible to the launcher; a heartbeat never turns it back into RUNNING).
  void heartbeat(std::uint64_t last_step_done);

  /// Publishes STARTING, waits until `matched()` (every expected peer endpoint discovered), publishes READY, then
  /// waits for RUN_START. Returns false on a signal or after `timeout_s`.
  bool wait_for_start(const std::function<bool()>& matched, ev4wd_RunControl& start, double timeout_s = 120.0);

  /// Sleeps in slices until `done()` holds, a signal arrives or the launcher sends RUN_STOP; every second calls
  /// `heartbeat()` (may be empty). Returns true if `done()` held.
  bool wait_until(const std::function<bool()>& done, const std::function<void()>& heartbeat = {});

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
  std::atomic<ev4wd_ServiceState> state_{ev4wd_SERVICE_STARTING};  // publish() may run on a listener thread
  std::atomic<std::uint32_t> fault_code_{0};
  std::uint64_t last_step_ = 0;
  bool stop_ = false;
};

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

/// Conversions: doubles pass unchanged.
VehicleState to_model(const ev4wd_VehicleState& s);

/// After its run a service stays until SIGINT / SIGTERM (the launcher or systemd stops everyone): peers may still
/// need its samples acknowledged.
inline void stay_until_shutdown() {
  while (!dds::ShutdownSignal::wait_for(std::chrono::seconds(1))) {
  }
}

enum class RunOutcome { kNotStarted, kStopped, kComplete };

/// The run protocol every stepping service shares: wait at the start barrier, announce RUNNING, then run the
/// service's lockstep loop (listener-driven; heartbeat while waiting) or its real-time loop. `Service` provides
/// matched(), start_lockstep(), done(), step(), stop_listening() and run_realtime(const ev4wd_RunControl&).
template <typename Service>
RunOutcome run_steps(ServiceShell& shell, Service& service, const ServiceOptions& o) {
  ev4wd_RunControl start{};
  if (!shell.wait_for_start([&] { return service.matched(); }, start)) {
    return RunOutcome::kNotStarted;
  }
  shell.publish(ev4wd_SERVICE_RUNNING, 0);
  bool complete = false;
  if (lockstep(o)) {
    service.start_lockstep();
    complete = shell.wait_until([&] { return service.done(); }, [&] { shell.heartbeat(service.step()); });
    service.stop_listening();
  } else {
    service.run_realtime(start);
    complete = service.done();
  }
  return complete ? RunOutcome::kComplete : RunOutcome::kStopped;
}

/// The end of a stepping service's run: one that never started exits at once (0 if it was asked to stop, 1 if
/// the start barrier failed); otherwise it publishes FAULT (`fault`), DONE (complete) or RUNNING (stopped early)
/// with its last step, logs how far it got, and stays until SIGINT / SIGTERM. Returns the exit code.
int finish_run(ServiceShell& shell, RunOutcome run, std::uint64_t step, std::uint64_t rejected_inputs,
               bool fault = false);

/// A service's main after option parsing: logging to `name`, the shutdown signal, and `body` (which sets the
/// service up and runs it, returning the exit code); anything the setup throws is logged as one error line and
/// gives exit code 1.
template <typename Body>
int serve(const std::string& name, const ServiceOptions& o, Body body) {
  setup_logging(name, o);
  dds::ShutdownSignal shutdown;
  try {
    return body();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

/// Validation of received samples: every double finite, indices in range.
bool valid(const ev4wd_VehicleState& s);
bool valid(const ev4wd_MotionDemand& s);
bool valid(const ev4wd_WheelState& s);
bool valid(const ev4wd_WheelCommand& s);
bool valid(const ev4wd_AllocatorStatus& s);
bool valid(const ev4wd_PlantStep& s);

}  // namespace ev4wd::svc

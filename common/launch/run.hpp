// One run of the distributed system, as the launcher drives it: a `Run` holds what the phases share, and each phase
// is a function over it, called by ev4wd-launch's main() in this order:
//   prepare   the options checked and resolved (domain, Cyclone configuration, kills, the output folder)
//   probe     the transport (RouDi for shm) and the domain: refused, or the next free one, if another system is live
//   start     the service processes spawned (none with --attach)
//   barrier   every service READY on ServiceStatus (discovery)
//   run_start RUN_START sent: the run's epoch
//   watch     until the recorder is done: heartbeats, the lockstep progress watchdog, --kill-wheel, exits, timeout
//   stop      RUN_STOP, the recorder's last summary, every process stopped by PID and reaped
//   merge     summary.json completed with the launcher's blocks ("launcher", "fault_injection", "realtime"...)
// start, barrier, run_start and watch throw on a run fault (the reason is in run_fault); stop and merge always run.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "launch/options.hpp"
#include "launch/process.hpp"
#include "runtime/shell.hpp"
#include "sim/sim_config.hpp"

namespace ev4wd::launch {

/// A service process of the run.
struct Child {
  std::string name;  ///< "recorder", "plant", "wheel-rl", "wheel-flfrrlrr"...
  std::vector<std::string> argv;
  Process process;
  bool injected = false;   ///< killed on purpose (--kill-wheel): its death is the experiment, not a failure
  bool tolerated = false;  ///< a wheel that exited on its own in a real-time run: the run goes on without it
  int64_t exited_ns = 0;   ///< when the launcher saw it exit during the run (tolerated exits)
};

/// Exited with code 0 by itself.
[[nodiscard]] bool child_ok(const Child& c);
/// "running", "exit N", "signal NAME", or how the launcher ended it.
[[nodiscard]] std::string describe(const Child& c);
/// Reaps whoever exited; the index of a child that exited unexpectedly (first seen; a child killed by --kill-wheel
/// is expected to exit), or -1.
int reap(std::vector<Child>& children);

/// --kill-wheel W@T: SIGKILL to wheel W's process at T seconds of the run.
struct Kill {
  std::size_t wheel = 0;
  double at_s = 0.0;
  std::size_t child = 0;  ///< index into the children
  bool done = false;
  int64_t killed_ns = 0;
};

/// Parses W@T; throws std::invalid_argument with the expected form.
Kill parse_kill(const std::string& text);

/// The launcher's own DDS entities on the domain of the run.
struct Control {
  dds::Participant participant;
  dds::Topic<ev4wd_ServiceStatus> status_topic;
  dds::Topic<ev4wd_RunControl> run_topic;
  dds::Reader<ev4wd_ServiceStatus> status_reader;
  dds::Writer<ev4wd_RunControl> run_writer;
  Control(int domain, const std::string& security_dir, dds::Clock clock, int64_t start_ns);
};

/// The last ServiceStatus of a service of the run.
struct Seen {
  ev4wd_ServiceStatus s{};
  int64_t rx_ns = 0;  ///< when the launcher took it
  bool hung = false;  ///< real time wheels: a hang episode already reported
};

struct Run {
  explicit Run(LaunchOptions options) : opt(std::move(options)) {}

  LaunchOptions opt;  ///< as resolved by prepare() and probe() (domain, transport, wheel processes...)
  // prepare
  bool domain_given = false;
  bool lock = true;  ///< lockstep
  SimConfig cfg;
  std::uint64_t steps = 0;
  std::string logs;  ///< absolute OUT/logs
  std::vector<Kill> kills;
  // probe
  std::uint64_t run_id = 0;  ///< carried by every service of this run: samples of another run are ignored
  int64_t launch_ns = 0;
  std::string transport_requested;
  std::string transport_note;
  std::unique_ptr<dds::RoudiLease> roudi;  ///< lives until finish(): after the services are reaped
  std::unique_ptr<Control> control;
  // start
  std::vector<Child> children;
  std::chrono::steady_clock::time_point t_launch = std::chrono::steady_clock::now();
  // barrier, run_start, watch
  std::vector<std::string> expected;  ///< the services' keys ("plant/0", "wheel/2", "tool/0" the recorder)
  std::map<std::string, Seen> status;
  double ready_s = 0.0;  ///< from the launch to every service READY (discovery; secured: with the handshakes)
  ev4wd_RunControl start{};
  bool run_started = false;
  std::chrono::steady_clock::time_point t_run{};
  int64_t epoch_ns = 0;  ///< t = 0 of the run: the real-time timers' common epoch; lockstep: when RUN_START was sent
  bool recorder_done = false;
  bool recorder_finished = false;  ///< DONE or FAULT: its summary.json is written
  std::string lockstep_fault;
  std::string run_fault;  ///< why the launcher ended the run early (a service died or hung, no progress)
  nlohmann::json rejoins = nlohmann::json::array();
  nlohmann::json hangs = nlohmann::json::array();
  std::uint64_t foreign_status = 0;
  // stop
  double run_wall_s = 0.0;
  int rc = 0;
};

/// --hold-roudi: RouDi started or found, held until SIGINT / SIGTERM. The exit code.
int hold_roudi(const LaunchOptions& o);
/// --roudi-config FILE: the memory configuration written. The exit code.
int write_roudi_config(const LaunchOptions& o);

/// Each returns 0, or the launcher's exit code (2: refused input; 1: failed).
int prepare(Run& run);
int probe(Run& run);

void start(Run& run);
void barrier(Run& run);
void run_start(Run& run);
void watch(Run& run);

void stop(Run& run);
void merge(Run& run);
/// The last word (FAILED or clean), RouDi released; the exit code.
int finish(Run& run);

/// Takes every ServiceStatus waiting: the run's services' into run.status (rejoins noted), others counted.
void poll_status(Run& run);
/// The child that runs the service with key `k` (nullptr if none, e.g. attached).
Child* child_of(Run& run, const std::string& k);

}  // namespace ev4wd::launch

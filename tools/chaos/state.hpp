// What the parts of ev4wd-chaos run share (docs/faults.md): the campaign's faults, the fault log, the run as seen on
// DDS (RUN_START's epoch, every service's last ServiceStatus), the processes by PID, the delayed actions, the counts.
// The scheduler says when, the actions do it, the observers watch; run.cpp wires them (run_campaign).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign.hpp"
#include "fault_log.hpp"
#include "launch/process.hpp"
#include "run.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::chaos {

/// A process of the run, by PID: seen on ServiceStatus, or started by this tool (a restart).
struct Proc {
  pid_t pid = -1;
  std::string service;   // "wheel/2"
  bool spawned = false;  // started by this tool (a restart): this tool reaps it
  bool reaped = false;
  int status = 0;
  bool signalled = false;  // this tool sent it SIGKILL / SIGTERM
  bool gone = false;       // seen to disappear
  int64_t gone_ns = 0;
  long rss_first = -1, rss_last = -1, rss_max = -1, fd_first = -1, fd_last = -1, fd_max = -1;
  // growth is counted from a sample once the process has run 2 s and the run 5 s (start-up and first touches of
  // preallocated buffers are not growth)
  long rss_base = -1, fd_base = -1;
  int64_t base_ns = 0;
  int64_t first_ns = 0, last_ns = 0;
  std::uint64_t samples = 0;
};

/// A delayed action: SIGCONT after a stop, a new process after a restart, the end of a self-reported fault.
struct Pending {
  int64_t at_ns = 0;
  std::size_t fault = 0;
  enum class What { kCont, kSpawn, kClear } what = What::kCont;
  pid_t pid = -1;
  std::vector<std::string> argv, env;
  std::string cwd;
  bool done = false;
};

Pending make_pending(int64_t at_ns, std::size_t fault, Pending::What what, pid_t pid);

/// "wheel/2" -> "wheel-rl", "tool/0" -> "recorder", "plant/0" -> "plant".
std::string target_of_key(const std::string& key);

struct CampaignState {
  CampaignState(const RunOptions& options, std::string out_dir, std::vector<Fault> planned);

  const RunOptions& ro;
  const std::string out;  ///< absolute output folder
  FaultLog log;
  const std::vector<Fault> faults;
  // the run, as seen on RunControl
  std::uint64_t run_id = 0;
  int64_t epoch = 0;
  double dt = 1e-3;
  std::uint64_t last_step = 0;
  bool stop_seen = false;
  bool recorder_done = false;
  // A system this tool started is in its process group: ServiceStatus from any other process (another system on the
  // domain: a launcher that found it busy refuses to start, and the domain's other system speaks on), and a
  // RUN_START of another run, are ignored, and no signal ever goes to a process outside the group.
  pid_t pgid = -1;
  std::uint64_t own_run_id = 0;  ///< not attached: the run id our services carry (the launcher passes --run-id)
  std::uint64_t foreign_status = 0;
  std::map<std::string, ev4wd_ServiceStatus> status;  ///< by service key
  std::map<pid_t, Proc> procs;
  std::map<pid_t, launch::Process> restarted;  ///< the processes this tool started: owned, reaped by it
  std::vector<Pending> pending;
  std::uint64_t injected = 0;
  std::uint64_t failed = 0;

  /// One line of the fault log, with the run's clocks.
  void event(nlohmann::json e, int64_t mono) { log.write(std::move(e), mono, epoch, dt); }
  /// Starts following `pid` (once).
  void track(pid_t pid, const std::string& service, bool spawned);
  [[nodiscard]] bool in_group(pid_t pid) const;
  /// The PID the service `key` last gave on ServiceStatus, -1 if none.
  [[nodiscard]] pid_t pid_of(const std::string& key) const;
};

}  // namespace ev4wd::chaos

// Process supervision, the one implementation of it: a child started with its argv and environment (posix_spawn:
// output to a file, stdin from /dev/null, a process group, a working directory), owned by PID, reaped, signalled,
// stopped with a timeout (SIGTERM, then SIGKILL) and described by its exit status. The launcher supervises the
// services with it, ev4wd-chaos the launcher and the services it restarts, the tests whatever they start.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ev4wd::launch {

/// SpawnSpec::process_group: the parent's group, or a group of its own (whose id is the child's PID); any other
/// value is the id of a group to join.
inline constexpr pid_t kSameGroup = -1;
inline constexpr pid_t kNewGroup = 0;

/// What to start and how.
struct SpawnSpec {
  std::vector<std::string> argv;     ///< argv[0]: the executable's path (no PATH search)
  std::vector<std::string> env;      ///< KEY=VALUE each; empty: this process's environment
  std::string output;                ///< stdout and stderr to this file; empty: inherited
  bool append = false;               ///< `output` appended to (default: truncated)
  std::string cwd;                   ///< working directory; empty: this process's
  pid_t process_group = kSameGroup;  ///< kSameGroup, kNewGroup or a group to join
};

/// How describe_wait_status names a signal: strsignal's description ("Killed") or the abbreviation ("KILL").
enum class SignalNames { kDescription, kAbbreviation };

/// A waitpid status as text: "exit N", "signal Killed" (or "signal KILL"), "?" for neither.
[[nodiscard]] std::string describe_wait_status(int status, SignalNames names = SignalNames::kDescription);

/// The scheduler state of any process from /proc/PID/stat (R running, S sleeping, T stopped, t traced, Z zombie...),
/// '?' if there is none.
[[nodiscard]] char process_state(pid_t pid);

/// True if `pid` is a live process (not gone, not a zombie).
[[nodiscard]] bool process_alive(pid_t pid);

/// A NUL-separated list as /proc gives it (/proc/PID/cmdline, /proc/PID/environ): one string per entry, in order
/// (what a supervisor restarting the process would use); empty if the file cannot be read.
[[nodiscard]] std::vector<std::string> read_nul_list(const std::string& path);

/// A child process, owned by PID: not copyable; the owner that drops it running kills (SIGKILL) and reaps it, so
/// that nothing outlives its supervisor by accident (release() hands it over on purpose).
class Process {
 public:
  Process() = default;
  /// Starts `spec`; on failure the Process is not started() and error() says why.
  [[nodiscard]] static Process spawn(const SpawnSpec& spec);
  ~Process();
  Process(Process&& other) noexcept;
  Process& operator=(Process&& other) noexcept;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }  ///< also after the child was reaped; -1 if never started
  [[nodiscard]] bool started() const { return pid_ > 0; }
  [[nodiscard]] const std::string& error() const { return error_; }
  /// Reaped: its exit status is known.
  [[nodiscard]] bool exited() const { return reaped_; }
  /// The waitpid status; meaningful once exited().
  [[nodiscard]] int status() const { return status_; }
  /// Exited by itself with code 0.
  [[nodiscard]] bool exited_cleanly() const;
  /// stop() had to send SIGKILL: it did not end within the grace time.
  [[nodiscard]] bool killed_after_timeout() const { return killed_after_timeout_; }

  /// Reaps the child if it has exited (never blocks); true if it has exited, now or before.
  bool poll();
  /// Waits up to `bound` for the child to exit; its waitpid status, or nullopt if it still runs.
  std::optional<int> wait_for(std::chrono::milliseconds bound);
  /// Waits for the child to exit; its waitpid status.
  int wait();
  /// Sends `sig` to the child (false if it was reaped, never started, or kill failed).
  bool signal(int sig) const;
  /// Sends `sig` to the child's process group (the child must lead one: kNewGroup).
  bool signal_group(int sig) const;
  /// SIGKILL and reap.
  void kill();
  /// SIGTERM (and SIGCONT: a stopped process handles SIGTERM only once it runs again), then SIGKILL if it has not
  /// ended within `grace`; reaped either way. True if it ended within `grace`.
  bool stop(std::chrono::duration<double> grace);
  /// Gives up ownership: the child is neither killed nor reaped by this object any more.
  void release();

 private:
  friend std::vector<Process*> stop_all(std::span<Process* const> procs, std::chrono::duration<double> grace);
  void reap_blocking();

  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
  bool killed_after_timeout_ = false;
  std::string error_;
};

/// Stops every running one of `procs` together: SIGTERM and SIGCONT to all, up to `grace` for all of them to end,
/// then SIGKILL to the rest; every one reaped. Returns the ones that needed SIGKILL.
std::vector<Process*> stop_all(std::span<Process* const> procs, std::chrono::duration<double> grace);

}  // namespace ev4wd::launch

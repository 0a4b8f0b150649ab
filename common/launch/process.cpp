#include "launch/process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <thread>
#include <utility>

extern char** environ;

namespace ev4wd::launch {
namespace {

/// How often a bounded wait looks again.
constexpr std::chrono::milliseconds kPollInterval{5};

std::vector<char*> pointers(std::vector<std::string>& strings) {
  std::vector<char*> out;
  out.reserve(strings.size() + 1);
  for (auto& s : strings) {
    out.push_back(s.data());
  }
  out.push_back(nullptr);
  return out;
}

}  // namespace

std::string describe_wait_status(int status, SignalNames names) {
  if (WIFEXITED(status)) {
    return "exit " + std::to_string(WEXITSTATUS(status));
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = names == SignalNames::kAbbreviation ? sigabbrev_np(sig) : strsignal(sig);
    return std::string("signal ") + (name != nullptr ? name : std::to_string(sig));
  }
  return "?";
}

char process_state(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(f, line);
  const std::size_t paren = line.rfind(')');
  return paren == std::string::npos || paren + 2 >= line.size() ? '?' : line[paren + 2];
}

bool process_alive(pid_t pid) {
  const char st = process_state(pid);
  return st != '?' && st != 'Z' && st != 'X';
}

std::vector<std::string> read_nul_list(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> out;
  for (std::string a; std::getline(f, a, '\0');) {
    out.push_back(a);
  }
  return out;
}

Process Process::spawn(const SpawnSpec& spec) {
  Process p;
  if (spec.argv.empty()) {
    p.error_ = "nothing to start (empty argv)";
    return p;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (!spec.output.empty()) {
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, spec.output.c_str(),
                                     O_WRONLY | O_CREAT | (spec.append ? O_APPEND : O_TRUNC), 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  }
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (!spec.cwd.empty()) {
    posix_spawn_file_actions_addchdir_np(&fa, spec.cwd.c_str());
  }
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  if (spec.process_group != kSameGroup) {
    posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&at, spec.process_group);
  }
  std::vector<std::string> argv = spec.argv;
  std::vector<std::string> env = spec.env;
  const std::vector<char*> args = pointers(argv);
  const std::vector<char*> envp = pointers(env);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &fa, &at, args.data(), env.empty() ? environ : envp.data());
  posix_spawnattr_destroy(&at);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    p.error_ = std::strerror(rc);
    return p;
  }
  p.pid_ = pid;
  return p;
}

Process::~Process() {
  if (started() && !reaped_) {
    kill();
  }
}

Process::Process(Process&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      reaped_(other.reaped_),
      status_(other.status_),
      killed_after_timeout_(other.killed_after_timeout_),
      error_(std::move(other.error_)) {}

Process& Process::operator=(Process&& other) noexcept {
  if (this != &other) {
    if (started() && !reaped_) {
      kill();
    }
    pid_ = std::exchange(other.pid_, -1);
    reaped_ = other.reaped_;
    status_ = other.status_;
    killed_after_timeout_ = other.killed_after_timeout_;
    error_ = std::move(other.error_);
  }
  return *this;
}

bool Process::exited_cleanly() const {
  return reaped_ && WIFEXITED(status_) && WEXITSTATUS(status_) == 0;
}

bool Process::poll() {
  if (!started() || reaped_) {
    return reaped_;
  }
  int st = 0;
  if (waitpid(pid_, &st, WNOHANG) == pid_) {
    reaped_ = true;
    status_ = st;
  }
  return reaped_;
}

std::optional<int> Process::wait_for(std::chrono::milliseconds bound) {
  const auto end = std::chrono::steady_clock::now() + bound;
  while (!poll()) {
    if (!started() || std::chrono::steady_clock::now() >= end) {
      return std::nullopt;
    }
    std::this_thread::sleep_for(kPollInterval);
  }
  return status_;
}

void Process::reap_blocking() {
  int st = 0;
  pid_t r = -1;
  do {
    r = waitpid(pid_, &st, 0);
  } while (r < 0 && errno == EINTR);
  reaped_ = true;
  status_ = r == pid_ ? st : status_;
}

int Process::wait() {
  if (started() && !reaped_) {
    reap_blocking();
  }
  return status_;
}

bool Process::signal(int sig) const {
  return started() && !reaped_ && ::kill(pid_, sig) == 0;
}

bool Process::signal_group(int sig) const {
  return started() && ::kill(-pid_, sig) == 0;
}

void Process::kill() {
  if (started() && !reaped_) {
    ::kill(pid_, SIGKILL);
    reap_blocking();
  }
}

bool Process::stop(std::chrono::duration<double> grace) {
  Process* self = this;
  return stop_all(std::span<Process* const>(&self, 1), grace).empty();
}

void Process::release() {
  pid_ = -1;
  reaped_ = false;
}

std::vector<Process*> stop_all(std::span<Process* const> procs, std::chrono::duration<double> grace) {
  for (Process* p : procs) {
    if (p->started() && !p->exited()) {
      p->signal(SIGTERM);
      p->signal(SIGCONT);  // a stopped (hung) process handles SIGTERM only once it runs again
    }
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(grace);
  while (std::chrono::steady_clock::now() < end) {
    bool all = true;
    for (Process* p : procs) {
      all = (!p->started() || p->poll()) && all;
    }
    if (all) {
      return {};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::vector<Process*> killed;
  for (Process* p : procs) {
    if (p->started() && !p->poll()) {
      p->kill();
      p->killed_after_timeout_ = true;
      killed.push_back(p);
    }
  }
  return killed;
}

}  // namespace ev4wd::launch

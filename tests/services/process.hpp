// Test helpers: a child process in its own process group (so that the launcher and everything it started can be
// killed together), killed and reaped by PID in the destructor whatever the test did; a private domain id.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "launch/process.hpp"

namespace ev4wd::testing {

/// A domain id of this test process's own (the launcher refuses a domain another system is live on; Cyclone's
/// domain ids are 0..232; the launcher's default domains are 100..199). Claimed for the process's lifetime by a lock
/// file (/tmp/ev4wd-test-domain-N.lock, flock: released when the process ends, however it ends), so two tests that
/// run at once never share one; tests/install/common.py claims from the same files. The search starts at
/// 1 + pid % 99; if all 99 are held, that one is taken unclaimed.
inline int private_domain() {
  static const int domain = [] {
    const int first = static_cast<int>(getpid() % 99);
    for (int i = 0; i < 99; ++i) {
      const int candidate = 1 + (first + i) % 99;
      const std::string path = "/tmp/ev4wd-test-domain-" + std::to_string(candidate) + ".lock";
      const int fd = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
      if (fd < 0) {
        continue;
      }
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
        return candidate;  // fd stays open: the claim lasts as long as this process
      }
      ::close(fd);
    }
    return 1 + first;
  }();
  return domain;
}

inline std::string bin(const std::string& exe) {
  return std::string(EV4WD_BIN_DIR) + "/" + exe;
}

/// A child in a process group of its own (launch::Process, the project's one supervision), so that the launcher
/// and everything it started can be killed together; the whole group is killed and the child reaped in the
/// destructor whatever the test did.
class ProcessGroup {
 public:
  /// Starts argv[0] with stdout+stderr to `log` (empty: inherit), in a new process group.
  ProcessGroup(std::vector<std::string> argv, const std::string& log = {}) {
    launch::SpawnSpec spec;
    spec.argv = std::move(argv);
    spec.output = log;
    spec.process_group = launch::kNewGroup;
    process_ = launch::Process::spawn(spec);
  }
  ~ProcessGroup() {
    if (process_.started() && !process_.exited()) {
      process_.signal_group(SIGKILL);  // the whole group: the launcher and the services it started
      process_.wait();
    }
    process_.signal_group(SIGKILL);  // stragglers whose parent is gone (no-op when the group is empty)
  }
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  [[nodiscard]] pid_t pid() const { return process_.pid(); }

  /// Waits for exit up to `bound`; returns the exit code, or -1 (timeout: the group is killed), or -2 (signal).
  int wait(std::chrono::seconds bound) {
    if (const auto st = process_.wait_for(bound)) {
      return WIFEXITED(*st) ? WEXITSTATUS(*st) : -2;
    }
    process_.signal_group(SIGKILL);
    process_.wait();
    return -1;
  }

  void terminate() { process_.signal(SIGTERM); }

 private:
  launch::Process process_;
};

/// `ev4wd-launch` on this test's private domain with one of deploy/cyclonedds/*.xml (`config`, a file name):
/// mode, scenario, strategy, duration (s) and output folder given; tests append what else they need.
inline std::vector<std::string> launcher_args(const std::string& mode, const std::string& scenario,
                                              const std::string& strategy, const std::string& duration,
                                              const std::string& out, const std::string& config) {
  return {bin("ev4wd-launch"),
          "--bin-dir",
          EV4WD_BIN_DIR,
          "--mode",
          mode,
          "--scenario",
          scenario,
          "--strategy",
          strategy,
          "--duration",
          duration,
          "--out",
          out,
          "--domain",
          std::to_string(private_domain()),
          "--dds-config",
          std::string(EV4WD_CYCLONEDDS_DIR) + "/" + config};
}

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  nlohmann::json j;
  f >> j;
  return j;
}

/// The leaves of a JSON object by dotted key ("losses_kj.copper"), for comparing two summaries key by key.
inline void flatten(const nlohmann::json& j, const std::string& prefix, std::map<std::string, nlohmann::json>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string k = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) {
      flatten(*it, k, out);
    } else {
      out[k] = *it;
    }
  }
}

inline std::string temp_dir(const std::string& name) {
  const std::string d =
      (std::filesystem::temp_directory_path() / ("ev4wd-test-" + std::to_string(getpid()) + "-" + name)).string();
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// trace.csv as columns by name.
inline std::map<std::string, std::vector<double>> read_trace(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> cols;
  if (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string n;
    while (std::getline(ss, n, ',')) {
      names.push_back(n);
    }
  }
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string v;
    for (std::size_t i = 0; i < names.size() && std::getline(ss, v, ','); ++i) {
      cols[names[i]].push_back(std::strtod(v.c_str(), nullptr));  // "nan" parses as NaN: tests catch it
    }
  }
  return cols;
}

/// The PID of the process in process group `pgid` whose argv[0] ends with `exe` and, if `wheel` is given, which
/// was started with `--wheel WHEEL` (-1 if none).
inline pid_t pid_in_group(pid_t pgid, const std::string& exe, const std::string& wheel = {}) {
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string d = e.path().filename().string();
    if (d.find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    std::ifstream stat(e.path() / "stat");
    std::string text;
    std::getline(stat, text);  // one line
    const auto close = text.rfind(')');
    if (close == std::string::npos) {
      continue;
    }
    std::istringstream rest(text.substr(close + 2));
    std::string state;
    long ppid = 0;
    long pgrp = 0;
    rest >> state >> ppid >> pgrp;
    if (pgrp != pgid || state == "Z") {
      continue;
    }
    const std::vector<std::string> argv = ev4wd::launch::read_nul_list((e.path() / "cmdline").string());
    if (argv.empty() || !argv[0].ends_with(exe)) {
      continue;
    }
    if (wheel.empty()) {
      return static_cast<pid_t>(std::stol(d));
    }
    for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
      if (argv[i] == "--wheel" && argv[i + 1] == wheel) {
        return static_cast<pid_t>(std::stol(d));
      }
    }
  }
  return -1;
}

inline pid_t wheel_pid_in_group(pid_t pgid, const std::string& name) {
  return pid_in_group(pgid, "ev4wd-wheel", name);
}

/// Waits until `log` contains `text` (true) or `bound` passed (false).
inline bool wait_for_log(const std::string& log, const std::string& text, std::chrono::seconds bound) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < until) {
    std::stringstream s;
    s << std::ifstream(log).rdbuf();
    if (s.str().find(text) != std::string::npos) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

inline std::string file_text(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

}  // namespace ev4wd::testing

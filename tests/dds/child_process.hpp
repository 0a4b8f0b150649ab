// A child process owned by PID (launch::Process, the project's one supervision): always killed (SIGKILL) and
// reaped on destruction, also when an assertion failed half-way through a test.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "launch/process.hpp"

namespace ev4wd::dds::testing {

class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> argv) {
    launch::SpawnSpec spec;
    spec.argv = std::move(argv);
    process_ = launch::Process::spawn(spec);
  }

  [[nodiscard]] pid_t pid() const { return process_.pid(); }
  [[nodiscard]] bool started() const { return process_.started(); }
  void signal(int sig) const { process_.signal(sig); }
  /// Waits up to `timeout` for the child to exit; returns its wait status, or nullopt if it still runs.
  std::optional<int> wait_for(std::chrono::milliseconds timeout) { return process_.wait_for(timeout); }

 private:
  launch::Process process_;
};

}  // namespace ev4wd::dds::testing

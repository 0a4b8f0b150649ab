// What the spy's tests share: reading what a tool wrote (JSON lines, whole files) and the foreign participant
// (probe/probe.c) on the test's private domain.
#pragma once

#include <signal.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"

namespace ev4wd::testing {

inline std::vector<nlohmann::json> read_lines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);) {
    if (!line.empty()) {
      out.push_back(nlohmann::json::parse(line));  // every line is one JSON object
    }
  }
  return out;
}

inline std::string slurp(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

/// The probe on this test's private domain, started and waited for (its entities exist once it says so).
class Probe {
 public:
  explicit Probe(const std::string& dir) : log_(dir + "/probe.log"), group_(probe_args(), log_) {
    EXPECT_TRUE(wait_for_log(log_, "probe ready", std::chrono::seconds(30))) << log_;
  }
  [[nodiscard]] pid_t pid() const { return group_.pid(); }
  /// SIGSTOP / SIGCONT: the probe stops writing and asserting its liveliness, then goes on.
  void pause(bool paused) const { kill(group_.pid(), paused ? SIGSTOP : SIGCONT); }
  int stop() {
    pause(false);
    group_.terminate();
    return group_.wait(std::chrono::seconds(30));
  }

 private:
  /// The probe inherits the test's environment: the same Cyclone configuration as the spy (unicast on loopback).
  static std::vector<std::string> probe_args() {
    setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml").c_str(), 1);
    return {EV4WD_PROBE, std::to_string(private_domain())};
  }
  std::string log_;
  ProcessGroup group_;
};

}  // namespace ev4wd::testing

// The distributed lockstep run reproduces ev4wd-sim: every number of summary.json that does not measure wall
// time or solver time is equal to 1e-9 relative (in practice bit for bit: the same components do the same
// arithmetic in the same order; doubles cross DDS unchanged).
#include <gtest/gtest.h>

#include <cmath>

#include "process.hpp"

namespace {

using namespace ev4wd::testing;

constexpr double kRelTol = 1e-9;
constexpr const char* kScenario = "accel-lanechange-decel";

// Keys that measure the machine, not the physics.
bool timing_key(const std::string& k) {
  return k == "wall_s" || k == "realtime_factor" || k.rfind("solve_time_us", 0) == 0 || k == "mode" ||
         k.rfind("launcher", 0) == 0 || k.rfind("recorder", 0) == 0;
}

void expect_same_summary(const nlohmann::json& sim, const nlohmann::json& up) {
  std::map<std::string, nlohmann::json> a, b;
  flatten(sim, "", a);
  flatten(up, "", b);
  int compared = 0;
  for (const auto& [k, v] : a) {
    if (timing_key(k)) {
      continue;
    }
    ASSERT_TRUE(b.count(k)) << k << " missing in the distributed summary";
    if (v.is_number()) {
      const double x = v.get<double>();
      const double y = b[k].get<double>();
      EXPECT_LE(std::abs(x - y), kRelTol * std::max(1.0, std::abs(x))) << k << ": sim " << x << ", up " << y;
      ++compared;
    } else {
      EXPECT_EQ(v, b[k]) << k;
    }
  }
  EXPECT_GT(compared, 40);
  EXPECT_TRUE(up["recorder"]["complete"].get<bool>());
  EXPECT_EQ(up["recorder"]["samples_lost"].get<int>(), 0);
}

void run_and_compare(const std::string& strategy, double duration_s, bool hosted, bool one_writer = false,
                     const std::string& scenario = kScenario) {
  const std::string dir = temp_dir(strategy + (hosted ? "-hosted" : "") + (one_writer ? "-one" : ""));
  const std::string d = std::to_string(duration_s);
  {
    ProcessGroup sim({bin("ev4wd-sim"), "--scenario", scenario, "--strategy", strategy, "--duration", d, "--no-trace",
                      "--out", dir + "/sim"},
                     dir + "/sim.log");
    ASSERT_EQ(sim.wait(std::chrono::seconds(120)), 0);
  }
  std::vector<std::string> args =
      launcher_args("lockstep", scenario, strategy, d, dir + "/up", "single-host-batch.xml");
  args.insert(args.end(), {"--no-trace", "--timeout", "150"});
  if (hosted) {
    args.emplace_back("--hosted-wheels");
  }
  if (one_writer) {
    args.emplace_back("--one-writer");
  }
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir << "/up.log and " << dir << "/up/logs";
  expect_same_summary(read_json(dir + "/sim/summary.json"), read_json(dir + "/up/summary.json"));
}

TEST(DistributedLockstep, StaticQpReproducesTheSimulator) {
  run_and_compare("static-qp", 3.0, false);
}

TEST(DistributedLockstep, MpcMotorReproducesTheSimulator) {
  run_and_compare("mpc-motor", 2.0, false);
}

TEST(DistributedLockstep, HostedWheelsReproduceTheSimulator) {
  run_and_compare("static-qp", 2.0, true);
}

// Seed 001's baseline on its own maneuver: tire workload usage (which needs mu and the lateral forces) too.
TEST(DistributedLockstep, TwuoReproducesTheSimulatorOnTheLaneChange) {
  run_and_compare("twuo", 2.0, true, false, "lanechange-80-high-mu");
}

TEST(DistributedLockstep, HostedWheelsWithOneWriterReproduceTheSimulator) {
  run_and_compare("even", 2.0, true, true);
}

TEST(DistributedLockstep, UnknownStrategyIsRefusedBeforeAnythingStarts) {
  const std::string dir = temp_dir("unknown");
  ProcessGroup up({bin("ev4wd-launch"), "--bin-dir", EV4WD_BIN_DIR, "--strategy", "no-such-strategy", "--out",
                   dir + "/up", "--domain", std::to_string(private_domain())},
                  dir + "/up.log");
  EXPECT_EQ(up.wait(std::chrono::seconds(30)), 2);
}

}  // namespace

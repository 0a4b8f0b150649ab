// Fault injection: one wheel process killed (SIGKILL by PID, `ev4wd-launch --kill-wheel rl@T`) in the middle of a
// run. Real time: the run completes over the three wheels left; the allocator declares the wheel dead, commands it
// zero torque and places the demand on the others; the vehicle keeps tracking. Lockstep: a run fault with a clear
// message. Assertions are on behaviour and physics, never on timing (the machine is shared).
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <thread>

#include "alloc/strategy.hpp"
#include "process.hpp"

namespace {

using namespace ev4wd::testing;

std::vector<std::string> launch_args(const std::string& mode, const std::string& strategy, const std::string& out) {
  std::vector<std::string> a = launcher_args(mode, "accel-lanechange-decel", strategy, "4", out,
                                             mode == "realtime" ? "single-host.xml" : "single-host-batch.xml");
  a.insert(a.end(), {"--trace-every", "1"});
  return a;
}

// The acceleration of accel-lanechange-decel starts at 2 s: the wheel dies at 1.5 s, in the cruise before it, and
// the three left must give the whole acceleration.
void realtime_kill(const std::string& strategy) {
  const std::string dir = temp_dir("wheel-kill-" + strategy);
  std::vector<std::string> args = launch_args("realtime", strategy, dir + "/up");
  args.insert(args.end(), {"--kill-wheel", "rl@1.5"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(120)), 0) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");

  // The launcher reports the kill, and every other process exited cleanly.
  ASSERT_TRUE(j.contains("fault_injection")) << dir;
  const auto& fi = j["fault_injection"];
  ASSERT_EQ(fi["kills"].size(), 1U);
  const auto& k = fi["kills"][0];
  EXPECT_EQ(k["wheel"], "rl");
  EXPECT_EQ(k["process"], "wheel-rl");
  EXPECT_TRUE(k["done"].get<bool>());
  EXPECT_EQ(k["exit"], "killed by fault injection (--kill-wheel)");
  EXPECT_TRUE(fi["others_exited_cleanly"].get<bool>());
  EXPECT_FALSE(j["launcher"]["all_exited_cleanly"].get<bool>()) << "one process was killed";
  EXPECT_EQ(j["realtime"]["wheels"].size(), 3U) << "the killed wheel writes no statistics";
  EXPECT_FALSE(j["realtime"]["wheels"].contains("rl"));

  // The allocator declared it dead (liveliness) after the kill, left it out of the allocation for good, and ran
  // the rest of the run on three wheels.
  ASSERT_TRUE(k["declared_dead"].get<bool>()) << dir;
  EXPECT_FALSE(k["alive_at_end"].get<bool>());
  EXPECT_FALSE(k["allocated_at_end"].get<bool>());
  EXPECT_GE(k["declared_dead_at_s"].get<double>(), k["killed_at_s"].get<double>());
  EXPECT_GE(k["excluded_at_s"].get<double>(), k["killed_at_s"].get<double>());
  EXPECT_GE(k["detection_latency_ms"].get<double>(), 0.0);
  EXPECT_GT(fi["steps_with_3_wheels"].get<std::uint64_t>(), 0U);
  EXPECT_GT(k["steps_recorded_without_it"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(j["recorder"]["steps_recorded"], j["recorder"]["steps_expected"]);

  // Behaviour from the trace (every step).
  const double ts = j["ts_s"].get<double>();
  const auto excluded = k["excluded_at_step"].get<std::uint64_t>();
  const auto dead = k["declared_dead_at_step"].get<std::uint64_t>();
  // On a loaded machine the allocator may leave the live rl out for staleness a few steps before the kill: it is
  // then planned zero at once, but its torque decays over a step or two while it still lives. After the kill it
  // gives nothing (the recorder has no state of it).
  const auto killed = k["killed_at_step"].get<std::uint64_t>();
  const auto tr = read_trace(dir + "/up/trace.csv");
  ASSERT_EQ(tr.at("t_s").size(), j["steps"].get<std::size_t>());
  for (const auto& [name, col] : tr) {
    for (std::size_t i = 0; i < col.size(); ++i) {
      ASSERT_TRUE(std::isfinite(col[i])) << name << " row " << i;
    }
  }
  double demand = 0.0;
  double unallocated = 0.0;
  std::size_t saturated_steps = 0;
  std::size_t short_unflagged = 0;
  double fx_max = 0.0;
  double vx_err_max = 0.0;
  double yaw_err_max = 0.0;
  std::size_t after = 0;
  std::size_t other_sets = 0;
  for (std::size_t i = 0; i < tr.at("t_s").size(); ++i) {
    const auto step = static_cast<std::uint64_t>(std::llround(tr.at("t_s")[i] / ts));
    if (step >= excluded) {
      EXPECT_EQ(tr.at("torque_planned_nm_rl")[i], 0.0) << "step " << step;  // zero planned from the exclusion on
    }
    if (step > std::max(excluded, killed) + 2) {
      EXPECT_EQ(tr.at("torque_nm_rl")[i], 0.0) << "step " << step;  // nothing comes from the dead wheel
    }
    if (step > dead) {
      ++after;
      if (static_cast<std::uint32_t>(tr.at("wheels_allocated")[i]) == 0b1011U) {  // fl, fr, rr
        const bool saturated =
            (static_cast<std::uint32_t>(tr.at("alloc_status")[i]) & ev4wd::alloc_status::kSaturated) != 0;
        if (saturated) {
          ++saturated_steps;
        } else {
          demand += std::abs(tr.at("fx_demand_n")[i]);
          unallocated += std::abs(tr.at("fx_unallocated_n")[i]);
        }
        if (std::abs(tr.at("fx_unallocated_n")[i]) > 50.0 && !saturated) {
          ++short_unflagged;
        }
      } else {
        ++other_sets;
      }
      fx_max = std::max(fx_max, std::abs(tr.at("fx_demand_n")[i]));
      vx_err_max = std::max(vx_err_max, std::abs(tr.at("vx_m_s")[i] - tr.at("vx_ref_m_s")[i]) * 3.6);
      yaw_err_max = std::max(yaw_err_max, std::abs(tr.at("yaw_rate_rad_s")[i] - tr.at("yaw_rate_ref_rad_s")[i]));
    }
  }
  ASSERT_GT(after, 1000U) << "the run goes on after the loss";
  EXPECT_GT(fx_max, 300.0) << "the demand after the loss is not trivial (the acceleration)";
  // The three alive wheels give the demand where they can: in the steps allocated over exactly those three (a
  // wheel state delayed by the loaded machine can exclude a live wheel for a few ticks: such steps are counted, not
  // judged), what could not be placed is small against the demand wherever the demand was within what they give.
  // Beyond it (fl is alone on its side: keeping Mz caps Fx at twice fl's limit, late in the acceleration) the step
  // is flagged saturated and the yaw moment is kept first (the shared guard, effectiveness/demand_cut.hpp): a shortfall
  // of more than 50 N is never left unflagged.
  EXPECT_LT(unallocated, 0.05 * demand) << "unallocated " << unallocated << " N of " << demand << " N (sums over "
                                        << "unsaturated steps; " << saturated_steps << " saturated, " << other_sets
                                        << " steps over another wheel set left out)";
  EXPECT_EQ(short_unflagged, 0U);
  EXPECT_LT(other_sets, after / 2) << "most steps after the loss are allocated over the three that are left";
  // ... and the vehicle keeps tracking the speed and yaw-rate references.
  EXPECT_LT(vx_err_max, 1.0) << "km/h";
  EXPECT_LT(yaw_err_max, 0.02) << "rad/s";
  // Physics of the dead wheel in the plant: its inverter is off, it rolls free, its tire drives nothing (a
  // small braking force: rolling and its own spin-up). A plant holding the dead wheel's last torque would push.
  // Checked over the last second, long after the loss. The others carry the acceleration.
  for (std::size_t i = 0; i < tr.at("t_s").size(); ++i) {
    if (tr.at("t_s")[i] >= 3.0) {
      ASSERT_LE(tr.at("fx_n_rl")[i], 0.0) << "t " << tr.at("t_s")[i];
      ASSERT_GT(tr.at("fx_n_fl")[i], 0.0) << "t " << tr.at("t_s")[i];
    }
  }
  EXPECT_GT(tr.at("torque_nm_rr").back(), 0.0);
  EXPECT_TRUE(std::isfinite(j["energy_kj"].get<double>()));
}

TEST(WheelKill, RealtimeStaticQpReallocatesOverTheThreeLeft) {
  realtime_kill("static-qp");
}

TEST(WheelKill, RealtimeEvenReallocatesOverTheThreeLeft) {
  realtime_kill("even");
}

// A wheel process that dies on its own (here: SIGKILL from outside the launcher, by PID) in a real-time run: the
// run goes on over the three wheels left and is recorded; the launcher says so and exits 1 (a process failed).
TEST(WheelKill, RealtimeSurvivesAWheelDyingOutsideFaultInjection) {
  const std::string dir = temp_dir("wheel-dies");
  ProcessGroup up(launch_args("realtime", "static-qp", dir + "/up"), dir + "/up.log");
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool running = false;
  while (!running && std::chrono::steady_clock::now() < until) {
    std::stringstream log;
    log << std::ifstream(dir + "/up.log").rdbuf();
    running = log.str().find("all services READY") != std::string::npos;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(running) << "see " << dir;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const pid_t rr = wheel_pid_in_group(up.pid(), "rr");
  ASSERT_GT(rr, 0) << "no wheel-rr process in the launcher's group";
  ASSERT_EQ(kill(rr, SIGKILL), 0);
  ASSERT_EQ(up.wait(std::chrono::seconds(120)), 1) << "see " << dir;
  std::stringstream log;
  log << std::ifstream(dir + "/up.log").rdbuf();
  EXPECT_NE(log.str().find("the run goes on over the wheels left"), std::string::npos) << log.str();
  const auto j = read_json(dir + "/up/summary.json");
  ASSERT_EQ(j["launcher"]["wheel_exits"].size(), 1U);
  EXPECT_EQ(j["launcher"]["wheel_exits"][0]["process"], "wheel-rr");
  EXPECT_EQ(j["launcher"]["wheel_exits"][0]["pid"].get<int>(), rr);
  EXPECT_FALSE(j["launcher"]["all_exited_cleanly"].get<bool>());
  EXPECT_FALSE(j.contains("fault_injection")) << "not an injected fault";
  EXPECT_EQ(j["recorder"]["steps_recorded"], j["recorder"]["steps_expected"]);
  EXPECT_GT(j["recorder"]["wheel_steps_lost"]["rr"]["steps"].get<std::uint64_t>(), 0U);
  const auto& a = j["realtime"]["allocator_wheels"]["wheels"]["rr"];
  EXPECT_FALSE(a["alive_at_end"].get<bool>());
  EXPECT_FALSE(a["allocated_at_end"].get<bool>());
  const auto tr = read_trace(dir + "/up/trace.csv");
  EXPECT_EQ(tr.at("torque_nm_rr").back(), 0.0);
  EXPECT_GT(tr.at("torque_nm_rl").back(), 0.0) << "the others carry the acceleration";
  EXPECT_TRUE(std::isfinite(j["energy_kj"].get<double>()));
}

TEST(WheelKill, LockstepKillIsARunFaultWithAClearMessage) {
  const std::string dir = temp_dir("wheel-kill-lockstep");
  std::vector<std::string> args = launch_args("lockstep", "static-qp", dir + "/up");
  args.insert(args.end(), {"--kill-wheel", "rl@0.3"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(120)), 1) << "see " << dir;
  std::stringstream log;
  log << std::ifstream(dir + "/up.log").rdbuf();
  EXPECT_NE(log.str().find("a lockstep run needs every wheel"), std::string::npos) << log.str();
  const auto j = read_json(dir + "/up/summary.json");
  ASSERT_TRUE(j.contains("fault_injection"));
  EXPECT_NE(j["fault_injection"]["lockstep_fault"].get<std::string>().find("--mode realtime"), std::string::npos);
  EXPECT_FALSE(j["launcher"]["all_exited_cleanly"].get<bool>());
}

TEST(WheelKill, BadRequestsAreRefusedBeforeAnythingStarts) {
  const std::string dir = temp_dir("wheel-kill-refused");
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{"--kill-wheel", "xx@1"}, std::vector<std::string>{"--kill-wheel", "rl"},
        std::vector<std::string>{"--kill-wheel", "rl@-1"}, std::vector<std::string>{"--kill-wheel", "rl@99"},
        std::vector<std::string>{"--kill-wheel", "rl@1", "--hosted-wheels"}}) {
    std::vector<std::string> args = launch_args("realtime", "static-qp", dir + "/up");
    args.insert(args.end(), extra.begin(), extra.end());
    ProcessGroup up(args, dir + "/up.log");
    EXPECT_EQ(up.wait(std::chrono::seconds(30)), 2) << extra[1];
  }
}

}  // namespace

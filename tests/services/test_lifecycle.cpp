// The distributed system off its nominal path: a wheel process restarted while a real-time run goes on (what
// systemd's Restart=on-failure does), a hung service, a lockstep run that stops making progress, two systems on one
// domain, a machine kept busy by other work. Every process is reaped by PID, also when an assertion fails. The
// assertions judge behaviour and bookkeeping; the only time bounds are the ones the issue sets (rejoin within 1 s,
// a hang noticed long before the old one-minute timeout), with the measured values printed.
#include <gtest/gtest.h>

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#include "launch/process.hpp"
#include "process.hpp"

namespace {

using namespace ev4wd::testing;

int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// Starts `argv` with environment `env` (both as /proc gave them: what a supervisor restarting the service would
/// use) in process group `pgid` (so that the test's ProcessGroup kills it too), output appended to `log`. The test
/// owns it: killed and reaped by PID at the end whatever happened.
ev4wd::launch::Process restart(const std::vector<std::string>& argv, const std::vector<std::string>& env, pid_t pgid,
                               const std::string& log) {
  ev4wd::launch::SpawnSpec spec;
  spec.argv = argv;
  spec.env = env;
  spec.output = log;
  spec.append = true;
  spec.process_group = pgid;
  return ev4wd::launch::Process::spawn(spec);
}

// Ten kill/restart cycles of wheel rl in one real-time run: each new process joins at the run's current step, the
// allocator takes it back (after its fresh, healthy states) within 1 s of the restart, the record is complete and
// its energy balance closes, and no replacement outlives the run.
TEST(Lifecycle, RealtimeWheelRestartedTenTimesRejoinsWithinOneSecond) {
  const std::string dir = temp_dir("restart-10");
  std::vector<std::string> args =
      launcher_args("realtime", "accel-lanechange-decel", "static-qp", "17", dir + "/up", "single-host.xml");
  args.insert(args.end(), {"--trace-every", "1"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_TRUE(wait_for_log(dir + "/up.log", "all services READY", std::chrono::seconds(60))) << "see " << dir;
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  std::vector<ev4wd::launch::Process> replacements;
  std::vector<int64_t> restarted_ns;
  for (int cycle = 0; cycle < 10; ++cycle) {
    const pid_t rl = wheel_pid_in_group(up.pid(), "rl");
    ASSERT_GT(rl, 0) << "cycle " << cycle << ": no wheel-rl process";
    const std::string proc = "/proc/" + std::to_string(rl);
    const std::vector<std::string> argv = ev4wd::launch::read_nul_list(proc + "/cmdline");
    const std::vector<std::string> env = ev4wd::launch::read_nul_list(proc + "/environ");
    ASSERT_FALSE(argv.empty());
    ASSERT_EQ(kill(rl, SIGKILL), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the supervisor's restart delay
    restarted_ns.push_back(monotonic_ns());
    replacements.push_back(restart(argv, env, up.pid(), dir + "/restarted-rl.console"));
    ASSERT_TRUE(replacements.back().started()) << replacements.back().error();
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  }
  const int rc = up.wait(std::chrono::seconds(120));
  ASSERT_NE(rc, -1) << "the launcher did not finish; see " << dir;
  // Nothing left running: the last replacement (not the launcher's child) exits once the launcher is gone; the
  // earlier ones were killed by the test.
  EXPECT_TRUE(replacements.back().wait_for(std::chrono::milliseconds(5000)).has_value())
      << "the replacement wheel outlived the run";

  const auto j = read_json(dir + "/up/summary.json");
  ASSERT_TRUE(j.contains("realtime")) << dir;
  const auto& rl = j["realtime"]["allocator_wheels"]["wheels"]["rl"];
  ASSERT_EQ(rl["rejoins"].size(), 10U) << rl.dump() << " see " << dir;
  std::string latencies;
  for (std::size_t i = 0; i < 10; ++i) {
    const double ms =
        static_cast<double>(rl["rejoins"][i]["readmitted_stamp_ns"].get<int64_t>() - restarted_ns[i]) * 1e-6;
    latencies += std::to_string(static_cast<int>(std::lround(ms))) + " ";
    EXPECT_GT(ms, 0.0) << "cycle " << i;
    EXPECT_LT(ms, 1000.0) << "cycle " << i << ": taken back " << ms << " ms after the restart";
  }
  std::printf("rejoin after restart, ms: %s\n", latencies.c_str());
  EXPECT_TRUE(rl["allocated_at_end"].get<bool>());
  EXPECT_EQ(j["launcher"]["rejoins"].size(), 10U);
  for (const auto& r : j["launcher"]["rejoins"]) {
    EXPECT_GT(r["joined_at_step"].get<std::uint64_t>(), 0U) << "a restarted wheel joins at the run's step";
  }
  // The record: every step, in order, none recorded without a wheel that was driving; the energy balance closes.
  EXPECT_EQ(j["recorder"]["steps_recorded"], j["recorder"]["steps_expected"]);
  EXPECT_EQ(j["recorder"]["samples_out_of_order"].get<std::uint64_t>(), 0U);
  EXPECT_TRUE(j["recorder"]["energy_balance_closes"].get<bool>())
      << "energy balance: " << j["energy_balance_rel_error"] << " against "
      << j["recorder"]["energy_balance_tolerance"];
  EXPECT_TRUE(j["recorder"]["complete"].get<bool>()) << j["recorder"].dump();
  const auto tr = read_trace(dir + "/up/trace.csv");
  for (const auto& [name, col] : tr) {
    for (std::size_t i = 0; i < col.size(); ++i) {
      ASSERT_TRUE(std::isfinite(col[i])) << name << " row " << i;
    }
  }
}

// SIGSTOP of the allocator in real time: the wheels go safe by themselves, the launcher notices the hang (not at
// its own timeout a minute later), ends the run with the reason and writes the summary.
TEST(Lifecycle, RealtimeHungAllocatorEndsTheRunWithTheReason) {
  const std::string dir = temp_dir("hung-allocator");
  ProcessGroup up(launcher_args("realtime", "accel-lanechange-decel", "static-qp", "4", dir + "/up", "single-host.xml"),
                  dir + "/up.log");
  ASSERT_TRUE(wait_for_log(dir + "/up.log", "all services READY", std::chrono::seconds(60))) << "see " << dir;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const pid_t alloc = pid_in_group(up.pid(), "ev4wd-allocator");
  ASSERT_GT(alloc, 0);
  ASSERT_EQ(kill(alloc, SIGSTOP), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = up.wait(std::chrono::seconds(40));  // the run was 4 s; the old launcher gave up after 64 s
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("launcher ended %.2f s after SIGSTOP\n", took);
  ASSERT_EQ(rc, 1) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  const std::string fault = j["launcher"]["run_fault"].get<std::string>();
  EXPECT_NE(fault.find("allocator"), std::string::npos) << fault;
  EXPECT_NE(fault.find("hung"), std::string::npos) << fault;
  ASSERT_EQ(j["launcher"]["hangs"].size(), 1U);
  std::printf("hang noticed after %.0f ms of silence\n", j["launcher"]["hangs"][0]["silent_ms"].get<double>());
  // The wheels went safe without commands.
  for (const char* w : {"fl", "fr", "rl", "rr"}) {
    EXPECT_GT(j["realtime"]["wheels"][w]["stale_steps"].get<std::uint64_t>(), 0U) << w;
  }
  EXPECT_FALSE(j["recorder"]["complete"].get<bool>()) << "the run was cut short";
}

// A lockstep run whose motion service hangs: the progress watchdog ends it and names, per service, its step and
// what it waits for.
TEST(Lifecycle, LockstepProgressWatchdogNamesWhatEachServiceWaitsFor) {
  const std::string dir = temp_dir("watchdog");
  std::vector<std::string> args = launcher_args("lockstep", "nedc", "even", "0", dir + "/up", "single-host-batch.xml");
  args.insert(args.end(), {"--progress-timeout", "2"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_TRUE(wait_for_log(dir + "/up.log", "all services READY", std::chrono::seconds(60))) << "see " << dir;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const pid_t motion = pid_in_group(up.pid(), "ev4wd-motion");
  ASSERT_GT(motion, 0);
  ASSERT_EQ(kill(motion, SIGSTOP), 0);
  ASSERT_EQ(up.wait(std::chrono::seconds(60)), 1) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  const std::string fault = j["launcher"]["run_fault"].get<std::string>();
  EXPECT_NE(fault.find("no step completed"), std::string::npos) << fault;
  EXPECT_NE(fault.find("waiting for MotionDemand"), std::string::npos) << fault;
  EXPECT_NE(fault.find("motion/0 (no ServiceStatus"), std::string::npos) << fault;
  EXPECT_NE(fault.find("state T"), std::string::npos) << fault;
}

// Two launchers on one domain at once: the second refuses with a clear message before it starts anything, the
// first finishes with the simulator's numbers.
TEST(Lifecycle, SecondLauncherOnABusyDomainRefuses) {
  const std::string dir = temp_dir("two-launchers");
  ProcessGroup a(
      launcher_args("lockstep", "accel-lanechange-decel", "static-qp", "4", dir + "/a", "single-host-batch.xml"),
      dir + "/a.log");
  ASSERT_TRUE(wait_for_log(dir + "/a.log", "processes started on domain", std::chrono::seconds(60))) << dir;
  ProcessGroup b(
      launcher_args("lockstep", "accel-lanechange-decel", "static-qp", "4", dir + "/b", "single-host-batch.xml"),
      dir + "/b.log");
  ASSERT_EQ(b.wait(std::chrono::seconds(60)), 2) << file_text(dir + "/b.log");
  EXPECT_NE(file_text(dir + "/b.log").find("is in use by another ev4wd system"), std::string::npos)
      << file_text(dir + "/b.log");
  EXPECT_FALSE(std::filesystem::exists(dir + "/b/summary.json"));
  ASSERT_EQ(a.wait(std::chrono::seconds(120)), 0) << "see " << dir;

  ProcessGroup sim({bin("ev4wd-sim"), "--scenario", "accel-lanechange-decel", "--strategy", "static-qp", "--duration",
                    "4", "--out", dir + "/sim"},
                   dir + "/sim.log");
  ASSERT_EQ(sim.wait(std::chrono::seconds(120)), 0);
  const auto ja = read_json(dir + "/a/summary.json");
  const auto js = read_json(dir + "/sim/summary.json");
  EXPECT_EQ(ja["energy_kj"].get<double>(), js["energy_kj"].get<double>());
  EXPECT_EQ(ja["tracking_sse"]["vx"].get<double>(), js["tracking_sse"]["vx"].get<double>());
  EXPECT_EQ(ja["launcher"]["foreign_status_samples"].get<std::uint64_t>(), 0U);
}

// Lockstep time is logical: with both cores kept busy by other work (spinning threads at normal priority), a
// lockstep run is slower but equal to ev4wd-sim, never failed.
TEST(Lifecycle, LockstepOnABusyMachineEqualsTheSimulator) {
  const std::string dir = temp_dir("busy");
  std::atomic<bool> stop{false};
  std::vector<std::thread> load;
  const unsigned n = std::max(1U, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < n; ++i) {
    load.emplace_back([&stop] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) {
        x = x * 1.0000001 + 1e-9;
      }
    });
  }
  ProcessGroup up(
      launcher_args("lockstep", "accel-lanechange-decel", "static-qp", "2", dir + "/up", "single-host-batch.xml"),
      dir + "/up.log");
  const int rc = up.wait(std::chrono::seconds(300));
  stop = true;
  for (auto& t : load) {
    t.join();
  }
  ASSERT_EQ(rc, 0) << file_text(dir + "/up.log");
  ProcessGroup sim({bin("ev4wd-sim"), "--scenario", "accel-lanechange-decel", "--strategy", "static-qp", "--duration",
                    "2", "--out", dir + "/sim"},
                   dir + "/sim.log");
  ASSERT_EQ(sim.wait(std::chrono::seconds(120)), 0);
  const auto ju = read_json(dir + "/up/summary.json");
  const auto js = read_json(dir + "/sim/summary.json");
  EXPECT_TRUE(ju["recorder"]["complete"].get<bool>());
  EXPECT_EQ(ju["energy_kj"].get<double>(), js["energy_kj"].get<double>());
  EXPECT_EQ(ju["tracking_sse"]["vx"].get<double>(), js["tracking_sse"]["vx"].get<double>());
  EXPECT_EQ(ju["tracking_sse"]["yaw_rate"].get<double>(), js["tracking_sse"]["yaw_rate"].get<double>());
}

// The recorder killed in the middle of a run: the launcher ends the run with the reason and writes a summary of
// what it knows, which claims nothing it does not hold; the trace holds whole rows only.
TEST(Lifecycle, KilledRecorderLeavesASummaryThatClaimsNothing) {
  const std::string dir = temp_dir("recorder-killed");
  std::vector<std::string> args = launcher_args("lockstep", "nedc", "even", "0", dir + "/up", "single-host-batch.xml");
  args.insert(args.end(), {"--trace-every", "1"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_TRUE(wait_for_log(dir + "/up.log", "all services READY", std::chrono::seconds(60))) << "see " << dir;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const pid_t rec = pid_in_group(up.pid(), "ev4wd-recorder");
  ASSERT_GT(rec, 0);
  ASSERT_EQ(kill(rec, SIGKILL), 0);
  ASSERT_EQ(up.wait(std::chrono::seconds(60)), 1) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  EXPECT_FALSE(j["recorder"]["complete"].get<bool>());
  EXPECT_TRUE(j["energy_kj"].is_null());
  EXPECT_NE(j["warning"].get<std::string>().find("NO RECORD"), std::string::npos);
  EXPECT_NE(j["launcher"]["run_fault"].get<std::string>().find("recorder exited during the run"), std::string::npos);
  const std::string trace = file_text(dir + "/up/trace.csv");
  ASSERT_FALSE(trace.empty());
  EXPECT_EQ(trace.back(), '\n') << "the trace ends with a whole row";
}

}  // namespace

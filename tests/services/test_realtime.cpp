// A short real-time run (1 kHz timers, latest-sample semantics): it completes, every process exits cleanly and
// the summary carries latency and deadline statistics; on both transports. No timing assertions (the machine is
// shared).
#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include "process.hpp"

namespace {

using namespace ev4wd::testing;

class DistributedRealtime : public ::testing::TestWithParam<std::string> {};

TEST_P(DistributedRealtime, ShortRunCompletesAndReportsLatency) {
  const std::string transport = GetParam();
  const std::string dir = temp_dir("realtime-" + transport);
  ProcessGroup up({bin("ev4wd-launch"),
                   "--bin-dir",
                   EV4WD_BIN_DIR,
                   "--mode",
                   "realtime",
                   "--scenario",
                   "accel-lanechange-decel",
                   "--strategy",
                   "static-qp",
                   "--duration",
                   "1",
                   "--out",
                   dir + "/up",
                   "--domain",
                   std::to_string(private_domain()),
                   "--no-trace",
                   "--dds-config",
                   std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml",
                   "--transport",
                   transport},
                  dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(90)), 0) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  EXPECT_EQ(j["mode"], "distributed-realtime");
  ASSERT_TRUE(j.contains("realtime"));
  EXPECT_EQ(j["realtime"]["wheels"].size(), 4U);
  for (const auto& [name, w] : j["realtime"]["wheels"].items()) {
    EXPECT_GT(w["latency_us"]["n"].get<int>(), 0) << name;
    EXPECT_GE(w["latency_us"]["max"].get<double>(), w["latency_us"]["p50"].get<double>()) << name;
  }
  EXPECT_TRUE(j["launcher"]["all_exited_cleanly"].get<bool>());
  EXPECT_EQ(j["transport"]["used"], transport) << j["transport"].dump();
  // The loop budget: every hop of the loop measured, in loop order, each a distribution (p50 <= p99 <= max).
  const auto& budget = j["realtime"]["loop_budget"];
  const std::vector<std::string> order = budget["order"];
  EXPECT_EQ(order, (std::vector<std::string>{"state_to_allocator", "allocator_to_solve", "solve", "solve_to_command",
                                             "command_to_wheel", "command_to_apply", "state_to_command",
                                             "state_to_apply", "command_write"}));
  for (const auto& name : order) {
    const auto& h = budget["hops"][name];
    EXPECT_GT(h["n"].get<int>(), 0) << name;
    EXPECT_LE(h["p50"].get<double>(), h["p99"].get<double>()) << name;
    EXPECT_LE(h["p99"].get<double>(), h["max"].get<double>()) << name;
  }
  // The four wheels' command hops are one histogram of all their samples: as many as the commands they took.
  std::uint64_t taken = 0;
  for (const auto& [name, w] : j["realtime"]["wheels"].items()) {
    taken += w["commands"]["taken"].get<std::uint64_t>();
  }
  EXPECT_EQ(budget["hops"]["command_to_wheel"]["n"].get<std::uint64_t>(), taken);
  // Every service says what scheduling it asked for and got (no --rt-priority here: SCHED_OTHER asked), lists its
  // threads (Cyclone's among them) and its page faults and context switches over the loop.
  const std::vector<std::string> services{"allocator", "motion",   "plant",    "recorder",
                                          "wheel-fl",  "wheel-fr", "wheel-rl", "wheel-rr"};
  for (const auto& name : services) {
    const auto& s = j["realtime"]["scheduling"][name];
    EXPECT_EQ(s["asked"]["policy"], "SCHED_OTHER") << name;
    EXPECT_EQ(s["granted"]["policy"], "SCHED_OTHER") << name;
    EXPECT_TRUE(s["refused"].empty()) << name;
    bool cyclone_receive_thread = false;
    for (const auto& t : s["threads"]) {
      cyclone_receive_thread = cyclone_receive_thread || t["name"].get<std::string>().rfind("recv", 0) == 0;
    }
    EXPECT_TRUE(cyclone_receive_thread) << name << ": " << s["threads"].dump();
    const auto& r = j["realtime"]["resources"][name];
    EXPECT_GE(r["loop"]["minor_faults"].get<int>(), 0) << name;
    EXPECT_GE(r["loop_thread"]["involuntary_context_switches"].get<int>(), 0) << name;
    EXPECT_GE(r["loop"]["voluntary_context_switches"].get<int>(),
              r["loop_thread"]["voluntary_context_switches"].get<int>())
        << name;
  }
  for (const auto& name : {"allocator", "plant", "motion", "wheel-fl"}) {
    EXPECT_GT(budget["wake_late"][name]["n"].get<int>(), 0) << name;
  }
  if (transport == "shm") {
    // Shared memory carries no liveliness (Cyclone 0.10 renews a lease from network traffic only): with the udp
    // lease of 50 ms every wheel was declared lost within 0.2 s and never came back. On shm no wheel may be lost.
    for (const auto& [name, w] : j["realtime"]["allocator_wheels"]["wheels"].items()) {
      EXPECT_EQ(w["liveliness_losses"].get<int>(), 0) << name;
      EXPECT_TRUE(w["alive_at_end"].get<bool>()) << name;
    }
    // Every sample arrives through iceoryx's listener thread: each service on shm (all but the recorder, a udp
    // process) has it under its own name, so that --rt-priority can raise it (before, it bore the process's name
    // and stayed SCHED_OTHER).
    for (const auto& name : services) {
      if (name == "recorder") {
        continue;
      }
      int listeners = 0;
      for (const auto& t : j["realtime"]["scheduling"][name]["threads"]) {
        listeners += t["name"] == "iox.listener" ? 1 : 0;
      }
      EXPECT_EQ(listeners, 1) << name << ": " << j["realtime"]["scheduling"][name]["threads"].dump();
    }
  }
}

// The allocator woken by the tick's fourth WheelState (--allocator-wake states): the run completes with every
// tick allocated and no service seen as hung. At SCHED_FIFO (when granted) a loop that waited holding its mutex
// kept the heartbeat thread out for over a second and the launcher stopped the run.
TEST(DistributedRealtimeWake, TheAllocatorWokenByStatesAllocatesEveryTickWithoutAHang) {
  const std::string dir = temp_dir("realtime-wake-states");
  std::vector<std::string> argv =
      launcher_args("realtime", "accel-lanechange-decel", "static-qp", "3", dir + "/up", "single-host.xml");
  argv.insert(argv.end(), {"--no-trace", "--rt-priority", "50", "--allocator-wake", "states"});
  ProcessGroup up(argv, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(90)), 0) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  EXPECT_TRUE(j["launcher"]["all_exited_cleanly"].get<bool>());
  EXPECT_TRUE(j["launcher"]["hangs"].empty()) << j["launcher"]["hangs"].dump();
  EXPECT_TRUE(j["launcher"]["run_fault"].is_null()) << j["launcher"]["run_fault"].dump();
  EXPECT_EQ(j["realtime"]["loop_budget"]["allocator_wait"]["n"].get<int>(), 3000);
}

/// Runs `argv` without the privilege to ask for real-time scheduling or to lock memory: as root, under capsh with
/// CAP_SYS_NICE and CAP_IPC_LOCK dropped; otherwise as is (an ordinary user has neither unless granted by limits).
/// Empty if that cannot be arranged (root without capsh, or a user whose limits grant SCHED_FIFO).
std::vector<std::string> unprivileged(const std::vector<std::string>& argv) {
  if (geteuid() != 0) {
    sched_param sp{};
    sp.sched_priority = 1;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
      sp.sched_priority = 0;
      sched_setscheduler(0, SCHED_OTHER, &sp);
      return {};
    }
    return argv;
  }
  for (const char* capsh : {"/usr/sbin/capsh", "/sbin/capsh", "/usr/bin/capsh"}) {
    if (access(capsh, X_OK) == 0) {
      std::string cmd = "exec";
      for (const auto& a : argv) {
        cmd += " '" + a + "'";
      }
      return {capsh, "--drop=cap_sys_nice,cap_ipc_lock", "--", "-c", cmd};
    }
  }
  return {};
}

// A real-time request that is refused still runs, and says so: every service reports SCHED_FIFO 50 asked and
// SCHED_OTHER granted, the refusals (its own thread, mlockall, Cyclone's threads) by name.
TEST(DistributedRealtimeRefused, ARefusedRealTimeRequestRunsAndSaysSo) {
  const std::string dir = temp_dir("realtime-refused");
  std::vector<std::string> argv =
      launcher_args("realtime", "accel-lanechange-decel", "static-qp", "1", dir + "/up", "single-host.xml");
  argv.insert(argv.end(), {"--no-trace", "--rt-priority", "50"});
  const std::vector<std::string> run = unprivileged(argv);
  if (run.empty()) {
    GTEST_SKIP() << "cannot run without real-time privilege here (root without capsh, or SCHED_FIFO granted)";
  }
  ProcessGroup up(run, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(90)), 0) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  EXPECT_TRUE(j["launcher"]["all_exited_cleanly"].get<bool>());
  for (const auto& name : {"allocator", "motion", "plant", "wheel-fl", "wheel-fr", "wheel-rl", "wheel-rr"}) {
    const auto& s = j["realtime"]["scheduling"][name];
    EXPECT_EQ(s["asked"]["policy"], "SCHED_FIFO") << name;
    EXPECT_EQ(s["asked"]["priority"], 50) << name;
    EXPECT_EQ(s["granted"]["policy"], "SCHED_OTHER") << name;
    EXPECT_EQ(s["granted"]["priority"], 0) << name;
    const std::string refused = s["refused"].dump();
    EXPECT_NE(refused.find("SCHED_FIFO 50"), std::string::npos) << name << ": " << refused;
    EXPECT_NE(refused.find("Cyclone thread recv"), std::string::npos) << name << ": " << refused;
    for (const auto& t : s["threads"]) {
      EXPECT_NE(t["policy"], "SCHED_FIFO") << name << " " << t.dump();
      if (t.contains("asked")) {
        EXPECT_TRUE(t.contains("refused")) << name << " " << t.dump();
      }
    }
  }
  EXPECT_EQ(j["realtime"]["scheduling"]["recorder"]["asked"]["policy"], "SCHED_OTHER");
  EXPECT_GT(j["realtime"]["loop_budget"]["hops"]["solve"]["n"].get<int>(), 0);
}

INSTANTIATE_TEST_SUITE_P(Transport, DistributedRealtime, ::testing::Values("udp", "shm"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace

// Locked and pre-faulted memory serves every allocation of the control loops: after its first tick no control
// service's loop thread takes a page fault (minor or major). Before one heap arena per process, the loop of the
// plant and of one wheel or another grew an arena of its own a page at a time (2,000-3,600 faults a run).
TEST(DistributedRealtimeMemory, NoControlLoopFaultsInAPageAfterItsStart) {
  const std::string dir = temp_dir("realtime-faults");
  std::vector<std::string> argv = launcher_args("realtime", "nedc", "mpc-motor", "4", dir + "/up", "single-host.xml");
  argv.insert(argv.end(), {"--no-trace", "--rt-priority", "50"});
  ProcessGroup up(argv, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(90)), 0) << "see " << dir;
  const auto j = read_json(dir + "/up/summary.json");
  for (const auto& name : {"allocator", "motion", "plant", "wheel-fl", "wheel-fr", "wheel-rl", "wheel-rr"}) {
    const auto& granted = j["realtime"]["scheduling"][name]["granted"];
    if (!granted["memory_lock"].get<bool>()) {
      GTEST_SKIP() << name << ": mlockall was refused here (no privilege), so its memory is not locked";
    }
    const auto& loop = j["realtime"]["resources"][name]["loop_thread"];
    EXPECT_EQ(loop["minor_faults"].get<int>(), 0) << name << ": " << loop.dump();
    EXPECT_EQ(loop["major_faults"].get<int>(), 0) << name << ": " << loop.dump();
  }
}

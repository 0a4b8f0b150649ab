// One real-time wheel service, driven by the test (which plays plant and allocator): with fresh commands it
// follows them; bad commands (non-finite, wrong wheel, bad mode) are dropped and counted; without a fresh command
// for its timeout it ramps to zero torque by itself and says so in WheelState.health; SIGTERM ends it cleanly.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <thread>

#include "control/wheel_unit.hpp"
#include "dds/all.hpp"
#include "process.hpp"
#include "runtime/shell.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::dds;
using namespace ev4wd::testing;

/// The test's side of one real-time wheel service: it plays plant (VehicleState), allocator (WheelCommand,
/// identity "allocator") and launcher (RunControl), and reads WheelState as the plant and the allocator would.
struct WheelRig {
  Participant p;
  Topic<ev4wd_VehicleState> vs_topic{p, Clock::kRealtime};
  Topic<ev4wd_WheelState> ws_topic{p, Clock::kRealtime};
  Topic<ev4wd_RunControl> run_topic{p, Clock::kRealtime};
  Topic<ev4wd_WheelCommand> cmd_topic{p, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                      svc::wheel_command_topic_name(0).c_str()};
  Writer<ev4wd_VehicleState> vs_writer{p, vs_topic, "plant"};
  Writer<ev4wd_WheelCommand> cmd_writer{p, cmd_topic, "allocator"};
  Writer<ev4wd_RunControl> run_writer{p, run_topic, "launcher"};
  Reader<ev4wd_WheelState> ws_reader{p, ws_topic};
  Reader<ev4wd_WheelState> ws_reader2{p, ws_topic};  // the wheel expects plant and allocator as readers

  explicit WheelRig(int domain) : p(domain) {}

  /// Waits for discovery both ways (and for `also` to match a reader), then sends a VehicleState and RUN_START for a
  /// 2 s run starting 300 ms from now.
  void start(const Writer<ev4wd_WheelCommand>* also = nullptr) {
    const auto t0 = std::chrono::steady_clock::now();
    while (cmd_writer.matched_readers() < 1 || ws_reader.matched_writers() < 1 || vs_writer.matched_readers() < 1 ||
           (also != nullptr && also->matched_readers() < 1)) {
      ASSERT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20)) << "wheel not discovered";
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ev4wd_VehicleState vs{};
    ASSERT_GE(vs_writer.write(vs), 0);
    ev4wd_RunControl rc{};
    rc.run_id = 1;
    rc.stamp_ns = svc::now_ns() + 300'000'000;
    rc.command = ev4wd_RUN_START;
    rc.clock = ev4wd_REALTIME_CLOCK;
    rc.last_step = 1999;
    rc.dt_s = 1e-3;
    ASSERT_GE(run_writer.write(rc), 0);
  }

  /// Answers every WheelState that arrived with a torque command computed from it; returns how many.
  int answer(double torque_nm, ev4wd_WheelState& last) {
    int n = 0;
    ev4wd_WheelState s{};
    while (ws_reader.take_one(s) == 1) {
      last = s;
      ev4wd_WheelCommand c{};
      c.wheel = 0;
      c.step = s.step;
      c.mode = ev4wd_MODE_TORQUE;
      c.torque_nm = torque_nm;
      c.state_stamp_ns = s.stamp_ns;
      cmd_writer.write(c);
      ++n;
    }
    return n;
  }
};

TEST(WheelService, GoesSafeWithoutFreshCommandsAndDropsBadOnes) {
  setenv("CYCLONEDDS_URI", (std::string("file://") + EV4WD_CYCLONEDDS_DIR + "/single-host.xml").c_str(), 1);
  const int domain = private_domain();
  const std::string dir = temp_dir("wheel");
  WheelRig rig(domain);
  ProcessGroup wheel({bin("ev4wd-wheel"), "--wheel", "fl", "--mode", "realtime", "--domain", std::to_string(domain),
                      "--command-modes", "torque,safe", "--scenario", "accel-lanechange-decel", "--duration", "2",
                      "--recorder", "false", "--log-file", dir + "/wheel.log"},
                     dir + "/wheel.console");
  rig.start();
  if (HasFatalFailure()) {
    return;
  }

  // Phase 1: answer every wheel state with a 30 Nm torque command; throw in three bad commands.
  constexpr double kTorqueNm = 30.0;
  ev4wd_WheelState s{};
  ev4wd_WheelState last{};
  int answered = 0;
  const auto phase1_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(700);
  while (std::chrono::steady_clock::now() < phase1_end) {
    while (rig.ws_reader.take_one(s) == 1) {
      last = s;
      ev4wd_WheelCommand c{};
      c.wheel = 0;
      c.step = s.step;
      c.mode = ev4wd_MODE_TORQUE;
      c.torque_nm = kTorqueNm;
      c.state_stamp_ns = s.stamp_ns;
      ++answered;
      if (answered == 50) {
        c.torque_nm = std::nan("");
      } else if (answered == 60) {
        c.wheel = 1;  // someone else's command on our topic
      } else if (answered == 70) {
        c.mode = ev4wd_MODE_VOLTAGE;  // this wheel accepts torque commands only
        c.u_q_v = 10.0;
      }
      rig.cmd_writer.write(c);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_GT(answered, 100) << "the wheel published too few states";
  EXPECT_NEAR(last.torque_nm, kTorqueNm, 0.05 * kTorqueNm) << "the wheel follows fresh commands";
  EXPECT_EQ(last.health & wheel_health::kCommandStale, 0U);
  EXPECT_EQ(last.rejected_samples, 3U);

  // Phase 2: silence. Within the timeout (5 periods), the ramp (3 ms) and the current loop's settling it is at zero.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  bool saw_stale = false;
  while (rig.ws_reader.take_one(s) == 1) {
    last = s;
    saw_stale = saw_stale || (s.health & wheel_health::kCommandStale) != 0;
  }
  EXPECT_TRUE(saw_stale);
  EXPECT_NE(last.health & wheel_health::kSafeState, 0U);
  EXPECT_NE(last.health & wheel_health::kCommandStale, 0U);
  EXPECT_LT(std::abs(last.torque_nm), 0.5);

  wheel.terminate();
  EXPECT_EQ(wheel.wait(std::chrono::seconds(10)), 0) << "see " << dir;
}

// A second writer on the wheel's command topic (any process on the domain can create one) floods it with 500 N m
// commands while the allocator answers every state with 30 N m: the wheel obeys the allocator only, keeps its
// real commands fresh, and every flood sample that reached it is counted (taken and dropped, or refused by DDS at
// the bounded queue); memory stays bounded by that queue.
TEST(WheelService, ObeysOnlyTheAllocatorAndCountsAFlood) {
  setenv("CYCLONEDDS_URI", (std::string("file://") + EV4WD_CYCLONEDDS_DIR + "/single-host.xml").c_str(), 1);
  const int domain = private_domain();
  const std::string dir = temp_dir("wheel-flood");
  WheelRig rig(domain);
  Participant intruder_side(domain);
  Topic<ev4wd_WheelCommand> cmd_topic_i(intruder_side, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                        svc::wheel_command_topic_name(0).c_str());
  Writer<ev4wd_WheelCommand> intruder(intruder_side, cmd_topic_i, "intruder");
  ProcessGroup wheel({bin("ev4wd-wheel"), "--wheel", "fl", "--mode", "realtime", "--domain", std::to_string(domain),
                      "--scenario", "accel-lanechange-decel", "--duration", "2", "--recorder", "false", "--log-file",
                      dir + "/wheel.log", "--stats-file", dir + "/stats.json"},
                     dir + "/wheel.console");
  rig.start(&intruder);
  if (HasFatalFailure()) {
    return;
  }

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> flooded{0};
  std::thread flood([&] {
    ev4wd_WheelCommand c{};
    c.wheel = 0;
    c.mode = ev4wd_MODE_TORQUE;
    c.torque_nm = 500.0;
    while (!stop.load() && flooded.load() < 100'000) {
      c.step = flooded.load();
      if (intruder.write(c) >= 0) {
        ++flooded;
      }
    }
  });
  constexpr double kTorqueNm = 30.0;
  ev4wd_WheelState last{};
  int answered = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1200);
  while (std::chrono::steady_clock::now() < end) {
    answered += rig.answer(kTorqueNm, last);
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  stop = true;
  flood.join();
  // Everything written has reached the wheel's reader (acknowledged); then give its listener time to drain.
  EXPECT_EQ(dds_wait_for_acks(intruder.handle(), DDS_SECS(5)), DDS_RETCODE_OK);
  EXPECT_EQ(dds_wait_for_acks(rig.cmd_writer.handle(), DDS_SECS(5)), DDS_RETCODE_OK);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_GT(answered, 100);
  EXPECT_NEAR(last.torque_nm, kTorqueNm, 0.05 * kTorqueNm) << "the wheel follows the allocator, not the flood";
  Writer<ev4wd_WheelCommand> broken(intruder_side, cmd_topic_i, "broken");
  for (auto t1 = std::chrono::steady_clock::now(); broken.matched_readers() < 1;) {
    ASSERT_LT(std::chrono::steady_clock::now() - t1, std::chrono::seconds(20));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // Then 500 samples that Cyclone's deserialiser refuses (an enum value out of range): logged once, counted.
  {
    ev4wd_WheelCommand bad{};
    const std::int32_t out_of_range = 7;  // what a foreign or broken writer sends: written as raw bytes
    std::memcpy(&bad.mode, &out_of_range, sizeof out_of_range);
    for (int i = 0; i < 500; ++i) {
      ASSERT_GE(broken.write(bad), 0);
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_GT(last.rejected_samples, 0U);
  wheel.terminate();
  ASSERT_EQ(wheel.wait(std::chrono::seconds(10)), 0) << "see " << dir;
  const std::string log = file_text(dir + "/wheel.log");
  std::size_t lines = 0;
  for (std::size_t at = log.find("Cyclone DDS: "); at != std::string::npos; at = log.find("Cyclone DDS: ", at + 1)) {
    ++lines;
  }
  EXPECT_LE(lines, 3U) << "Cyclone's refusals are rate limited";
  const std::size_t total = log.find("Cyclone DDS logged ");
  ASSERT_NE(total, std::string::npos) << log;
  EXPECT_GE(std::stoul(log.substr(total + 19)), 1U) << "and counted (those that reached it: the writer keeps 1)";
  const auto j = read_json(dir + "/stats.json");
  const auto& c = j["fl"]["commands"];
  const std::uint64_t counted = c["not_from_allocator"].get<std::uint64_t>() +
                                c["refused_by_dds"].get<std::uint64_t>() + c["lost_in_transport"].get<std::uint64_t>();
  std::printf("flood: %llu written, %s at the wheel\n", static_cast<unsigned long long>(flooded.load()),
              c.dump().c_str());
  EXPECT_GT(c["not_from_allocator"].get<std::uint64_t>(), 0U);
  // A flood sample is counted once, when it reaches the wheel. On a quiet machine every one did (100,000 of
  // 100,000); on a busy one the wheel's bounded queue holds the writers back and a KEEP_LAST 1 writer replaces its
  // own unsent samples, which then never reach the wheel (60-97 % reached with a build running beside).
  EXPECT_LE(counted, flooded.load());
  const std::uint64_t own = c["taken"].get<std::uint64_t>() - c["not_from_allocator"].get<std::uint64_t>();
  EXPECT_LE(own, static_cast<std::uint64_t>(answered));
  EXPECT_GT(own, static_cast<std::uint64_t>(answered) / 2) << "the allocator's commands reach the wheel";
}

// A command that names no state (state_stamp_ns 0: an allocator that has not seen this wheel yet, as after a
// restart or an attach) is obeyed but is no loop latency: it once matched the wheel's initial 0 and entered the
// statistics as the machine's uptime.
TEST(WheelService, ACommandWithoutAStateStampIsNoLatency) {
  setenv("CYCLONEDDS_URI", (std::string("file://") + EV4WD_CYCLONEDDS_DIR + "/single-host.xml").c_str(), 1);
  const int domain = private_domain();
  const std::string dir = temp_dir("wheel-stamp");
  WheelRig rig(domain);
  ProcessGroup wheel({bin("ev4wd-wheel"), "--wheel", "fl", "--mode", "realtime", "--domain", std::to_string(domain),
                      "--scenario", "accel-lanechange-decel", "--duration", "2", "--recorder", "false", "--log-file",
                      dir + "/wheel.log", "--stats-file", dir + "/stats.json"},
                     dir + "/wheel.console");
  rig.start();
  if (HasFatalFailure()) {
    return;
  }
  ev4wd_WheelCommand unstamped{};
  unstamped.wheel = 0;
  unstamped.mode = ev4wd_MODE_TORQUE;
  unstamped.torque_nm = 10.0;
  ASSERT_GE(rig.cmd_writer.write(unstamped), 0);  // before the wheel's first state: both stamps are 0
  ev4wd_WheelState last{};
  int answered = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(800);
  while (std::chrono::steady_clock::now() < end) {
    answered += rig.answer(10.0, last);
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_GT(answered, 100) << "the wheel published too few states";
  wheel.terminate();
  ASSERT_EQ(wheel.wait(std::chrono::seconds(10)), 0) << "see " << dir;
  const auto j = read_json(dir + "/stats.json");
  const double max_us = j["fl"]["latency_us"]["max"].get<double>();
  // A state answered by the test within the run is at most its length old; the uptime would be far more.
  EXPECT_LT(max_us, 2.5e6) << j.dump();
}

}  // namespace

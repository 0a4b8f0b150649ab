// ev4wd-spy: its decoding and step counting (no DDS), one in-process check with writers of our own (bad samples are
// counted, never fatal), and the tool beside real runs started by the launcher: a lockstep run is reported (four
// wheels alive, allocator status, steps, every service DONE) and not disturbed (energy bit for bit the same with
// and without the spy); a wheel killed in a real-time run is reported lost while the others stay alive; bad
// options exit 2. Every process in its own group, killed and reaped by PID even when an assertion fails; private
// domain; no timing assertions.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include "alloc/strategy.hpp"
#include "control/wheel_unit.hpp"
#include "process.hpp"
#include "spy.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::testing;

// ---- without DDS ----------------------------------------------------------------------------------------------

TEST(Spy, DecodesStatusAndHealthBitsByName) {
  EXPECT_TRUE(spy::alloc_status_names(alloc_status::kOk).empty());
  EXPECT_EQ(spy::alloc_status_names(alloc_status::kSaturated | alloc_status::kNoInputs),
            (std::vector<std::string>{"saturated", "no_inputs"}));
  EXPECT_EQ(spy::alloc_status_names(1U << 20), (std::vector<std::string>{"bit 20"}));
  EXPECT_EQ(spy::wheel_health_names(wheel_health::kVoltageLimited | wheel_health::kCommandStale),
            (std::vector<std::string>{"voltage_limited", "command_stale"}));
  EXPECT_EQ(spy::join_names(spy::wheel_health_names(wheel_health::kSafeState | wheel_health::kTorqueLimited)),
            "safe_state|torque_limited");
  EXPECT_EQ(spy::join_names({}), "ok");
}

TEST(Spy, CountsStepGapsPerInterval) {
  spy::StepStream s;
  for (const std::uint64_t k : {0U, 1U, 2U, 5U, 6U, 10U}) {
    s.valid(k, 0);
  }
  s.invalid(0);
  const spy::StreamCounts c = s.take_interval();
  EXPECT_EQ(c.samples, 6U);
  EXPECT_EQ(c.gaps, 2U);
  EXPECT_EQ(c.lost, 5U);  // 3, 4 and 7, 8, 9
  EXPECT_EQ(c.invalid, 1U);
  EXPECT_EQ(c.backwards, 0U);
  s.valid(0, 0);  // a new run
  EXPECT_EQ(s.take_interval().backwards, 1U);
  EXPECT_EQ(s.total().samples, 7U);
  EXPECT_EQ(s.total().lost, 5U);
  EXPECT_EQ(s.last_step(), 0U);
}

TEST(Spy, ParsesTopicGroups) {
  EXPECT_FALSE(spy::Groups{}.has(spy::Group::kPlantStep));  // default: all but plant-step
  EXPECT_TRUE(spy::Groups{}.has(spy::Group::kWheelState));
  const spy::Groups g = spy::parse_groups({"status", "allocator"});
  EXPECT_EQ(g.names(), (std::vector<std::string>{"status", "allocator"}));
  EXPECT_TRUE(spy::parse_groups({"all"}).has(spy::Group::kPlantStep));
  EXPECT_THROW(spy::parse_groups({"status", "wheels"}), std::invalid_argument);
}

// The spy cannot hold a writer back: best effort on every per-step topic (no acknowledgements, no retransmits, no
// writer history kept for it), reliable and transient-local only where the writers keep one sample per instance.
TEST(Spy, ObserverQosIsCompatibleAndNeverReliableOnPerStepTopics) {
  using dds::TopicKind;
  for (const TopicKind k : {TopicKind::kWheelCommand, TopicKind::kWheelState, TopicKind::kVehicleState,
                            TopicKind::kMotionDemand, TopicKind::kAllocatorStatus, TopicKind::kPlantStep}) {
    const dds::QosSpec s = spy::observer_spec(k);
    EXPECT_FALSE(s.reliable);
    EXPECT_FALSE(s.transient_local);
    EXPECT_GT(s.history_depth, 0) << "keep-last";
    EXPECT_EQ(s.deadline_ns, DDS_INFINITY) << "compatible with the real-time offer";
    EXPECT_EQ(s.liveliness_lease_ns, DDS_INFINITY) << "compatible with every lease";
  }
  for (const TopicKind k : {TopicKind::kRunControl, TopicKind::kServiceStatus}) {
    const dds::QosSpec s = spy::observer_spec(k);
    EXPECT_TRUE(s.reliable);
    EXPECT_TRUE(s.transient_local) << "a late spy still sees the last state";
    EXPECT_GT(s.history_depth, 0);
    EXPECT_EQ(dds::qos_spec(k, dds::Clock::kRealtime).history_depth, 1) << "the writer keeps one per instance";
  }
}

TEST(Spy, WheelLivelinessFromWriterIdentities) {
  std::array<dds::WriterInfo, 3> w{};
  auto name = [](dds::WriterInfo& i, const char* id) { std::snprintf(i.identity.data(), i.identity.size(), "%s", id); };
  name(w[0], "wheel=fl");
  w[0].matched = w[0].alive = true;
  name(w[1], "wheel=rl,rr");  // one writer for two wheels, its lease expired
  w[1].matched = true;
  name(w[2], "allocator");
  w[2].matched = w[2].alive = true;
  const spy::WheelLiveness l = spy::wheel_liveness(w);
  EXPECT_EQ(l.alive, 0b0001U);
  EXPECT_EQ(l.lost, 0b1100U);
  EXPECT_EQ(l.known, 0b1101U);
  EXPECT_EQ(spy::liveliness_name(w[1]), "lost");
  w[1].matched = false;
  EXPECT_EQ(spy::liveliness_name(w[1]), "gone");
}

TEST(Spy, RendersAReportWithoutAnySample) {
  const nlohmann::json r = {{"spy", {{"report", 1}, {"t_s", 1.0}, {"interval_s", 1.0}, {"final", false}}},
                            {"allocator", nullptr},
                            {"vehicle", nullptr},
                            {"topics", nlohmann::json::object()}};
  const std::string text = spy::render_text(r);
  EXPECT_NE(text.find("no AllocatorStatus seen"), std::string::npos) << text;
  EXPECT_NE(text.find("no VehicleState seen"), std::string::npos) << text;
}

// ---- in process, with our own writers ----------------------------------------------------------------------------

TEST(Spy, CountsInvalidSamplesAndKeepsReporting) {
  setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml").c_str(), 1);
  dds::Participant writer_side(private_domain());
  dds::Topic<ev4wd_WheelState> topic(writer_side, dds::Clock::kRealtime);
  dds::Writer<ev4wd_WheelState> writer(writer_side, topic, "wheel=rl");
  dds::Participant spy_side(private_domain());
  spy::Spy s(spy_side, spy::parse_groups({"wheel-state"}));
  // Discovery, bounded (not a timing assertion: the bound only keeps a broken setup from hanging).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (writer.matched_readers() < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GE(writer.matched_readers(), 1);
  static_cast<void>(s.report(svc::now_ns(), 0.0, 1.0, false));  // nothing yet; resets the interval

  ev4wd_WheelState w{};
  w.wheel = 2;
  for (const std::uint64_t k : {1U, 2U, 3U, 7U}) {
    w.step = k;
    w.torque_nm = 10.0 * static_cast<double>(k);
    ASSERT_GE(writer.write(w), 0);
  }
  w.step = 8;
  w.torque_nm = std::numeric_limits<double>::quiet_NaN();
  ASSERT_GE(writer.write(w), 0);
  w.wheel = 9;  // no such wheel
  w.torque_nm = 1.0;
  w.step = 9;
  ASSERT_GE(writer.write(w), 0);
  // Everything written arrives (one process, loopback); bounded wait for it.
  nlohmann::json r;
  std::uint64_t samples = 0;
  std::uint64_t invalid = 0;
  const auto until2 = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((samples < 4 || invalid < 2) && std::chrono::steady_clock::now() < until2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    s.poll(svc::now_ns());
    r = s.report(svc::now_ns(), 1.0, 1.0, false);
    samples += r["topics"]["WheelState"]["samples"].get<std::uint64_t>();
    invalid += r["topics"]["WheelState"]["invalid"].get<std::uint64_t>();
    if (samples >= 4 && invalid >= 2) {
      break;
    }
  }
  EXPECT_EQ(samples, 4U);
  EXPECT_EQ(invalid, 2U);
  EXPECT_EQ(r["topics"]["WheelState"]["total_steps_lost"], 3U);  // 4, 5, 6
  const auto& rl = r["wheels"]["rl"];
  EXPECT_EQ(rl["step"], 7U) << "the invalid sample is not shown";
  EXPECT_EQ(rl["torque_nm"].get<double>(), 70.0);
  EXPECT_TRUE(rl["alive"].get<bool>());
  EXPECT_EQ(r["wheels_alive"], "rl");
  EXPECT_FALSE(r["wheels"]["fl"]["alive"].get<bool>());
  EXPECT_FALSE(r["wheels"]["fl"]["lost"].get<bool>()) << "never seen is not lost";
  EXPECT_EQ(r["wheels"]["fl"]["liveliness"], "none");
  // Both outputs survive NaN and the report goes on.
  EXPECT_NO_THROW(static_cast<void>(spy::render_text(r)));
  EXPECT_NO_THROW(static_cast<void>(r.dump()));
}

// ---- the tool beside real runs --------------------------------------------------------------------------------

std::vector<nlohmann::json> read_lines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);) {
    if (!line.empty()) {
      out.push_back(nlohmann::json::parse(line));  // every line is one JSON object
    }
  }
  return out;
}

std::string slurp(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

std::vector<std::string> spy_args(const std::string& out, const std::string& config, const char* interval) {
  return {bin("ev4wd-spy"),
          "--domain",
          std::to_string(private_domain()),
          "--json",
          "--interval",
          interval,
          "--duration",
          "300",  // a bound; the test stops it with SIGTERM once the run is over
          "--output",
          out,
          "--dds-config",
          std::string(EV4WD_CYCLONEDDS_DIR) + "/" + config};
}

/// Starts the spy and waits (bounded) for its first report: it is on the domain before the system starts.
void wait_for_first_report(const std::string& path) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < until) {
    if (slurp(path).find('\n') != std::string::npos) {
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL() << "no report from the spy in " << path;
}

std::vector<std::string> launch_args(const std::string& mode, const std::string& out, const std::string& config,
                                     const std::string& duration) {
  std::vector<std::string> a = launcher_args(mode, "accel-lanechange-decel", "static-qp", duration, out, config);
  a.insert(a.end(), {"--no-trace", "--timeout", "150"});
  return a;
}

const std::vector<std::string> kServices{"plant/0", "motion/0", "allocator/0", "wheel/0",
                                         "wheel/1", "wheel/2",  "wheel/3",     "tool/0"};

TEST(SpyRun, LockstepRunIsReportedAndNotDisturbed) {
  const std::string dir = temp_dir("spy-lockstep");
  const std::string lines = dir + "/spy.jsonl";
  {
    ProcessGroup spy(spy_args(lines, "single-host.xml", "0.1"), dir + "/spy.log");
    wait_for_first_report(lines);
    ProcessGroup up(launch_args("lockstep", dir + "/with", "single-host-batch.xml", "3"), dir + "/with.log");
    ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // a report after the run
    spy.terminate();
    ASSERT_EQ(spy.wait(std::chrono::seconds(30)), 0) << "SIGTERM: clean exit; see " << dir << "/spy.log";
  }
  {
    ProcessGroup up(launch_args("lockstep", dir + "/without", "single-host-batch.xml", "3"), dir + "/without.log");
    ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir;
  }
  const auto with = read_json(dir + "/with/summary.json");
  const auto without = read_json(dir + "/without/summary.json");
  // The spy does not disturb a lockstep run: the same numbers, bit for bit.
  EXPECT_EQ(with["energy_kj"].get<double>(), without["energy_kj"].get<double>());
  EXPECT_EQ(with["tracking_sse"]["vx"].get<double>(), without["tracking_sse"]["vx"].get<double>());
  EXPECT_EQ(with["steps"], without["steps"]);
  EXPECT_TRUE(with["recorder"]["complete"].get<bool>());

  const std::vector<nlohmann::json> reports = read_lines(lines);
  ASSERT_GE(reports.size(), 2U) << lines;
  const nlohmann::json& last = reports.back();
  EXPECT_TRUE(last["spy"]["final"].get<bool>());
  EXPECT_EQ(last["spy"]["subscriptions"], 1U) << "per-step readers from RUN_START";
  EXPECT_FALSE(last["spy"]["subscribed"].get<bool>()) << "... to RUN_STOP";
  EXPECT_EQ(last["spy"]["subscribe_errors"], 0U);
  bool four_alive = false;
  bool allocator_seen = false;
  bool start_seen = false;
  std::uint64_t previous_step = 0;
  std::set<std::uint64_t> steps;
  for (const auto& r : reports) {
    if (r["run_control"]["last"].is_null()) {
      EXPECT_FALSE(r["spy"]["subscribed"].get<bool>()) << "no per-step reader before RUN_START (start barriers)";
    }
    four_alive = four_alive || (r["wheels_alive_mask"] == 15U && r["wheels"]["fl"]["alive"].get<bool>() &&
                                r["wheels"]["fr"]["alive"].get<bool>() && r["wheels"]["rl"]["alive"].get<bool>() &&
                                r["wheels"]["rr"]["alive"].get<bool>());
    if (r["allocator"].is_object()) {
      allocator_seen = true;
      EXPECT_TRUE(r["allocator"]["status_names"].is_array());
      EXPECT_EQ(r["allocator"]["wheels_alive_mask"], 15U) << "lockstep: the allocator counts every wheel";
    }
    for (const auto& c : r["run_control"]["seen"]) {
      start_seen = start_seen || c["command"] == "RUN_START";
    }
    if (r["vehicle"].is_object()) {
      const auto k = r["vehicle"]["step"].get<std::uint64_t>();
      EXPECT_GE(k, previous_step) << "steps never go backwards within one run";
      previous_step = k;
      steps.insert(k);
    }
    for (const auto& [name, t] : r["topics"].items()) {
      EXPECT_EQ(t["invalid"], 0U) << name;
    }
  }
  EXPECT_TRUE(four_alive);
  EXPECT_TRUE(allocator_seen);
  EXPECT_TRUE(start_seen);
  // Steps advance to the end of the run (3 s of 1 ms steps).
  ASSERT_TRUE(last["vehicle"].is_object());
  EXPECT_GE(last["vehicle"]["step"].get<std::uint64_t>(), with["steps"].get<std::uint64_t>() - 1);
  EXPECT_GE(last["allocator"]["step"].get<std::uint64_t>(), with["steps"].get<std::uint64_t>() - 1);
  EXPECT_GT(last["topics"]["WheelState"]["total_samples"].get<std::uint64_t>(), 0U);
  EXPECT_GT(last["topics"]["WheelCommand"]["total_samples"].get<std::uint64_t>(), 0U);
  for (const auto& k : kServices) {
    ASSERT_TRUE(last["services"].contains(k)) << k;
    EXPECT_EQ(last["services"][k]["state"], "DONE") << k;
    EXPECT_EQ(last["services"][k]["fault_code"], 0U) << k;
  }
}

TEST(SpyRun, RealtimeWheelKillIsReportedWhileTheOthersStayAlive) {
  const std::string dir = temp_dir("spy-kill");
  const std::string lines = dir + "/spy.jsonl";
  ProcessGroup spy(spy_args(lines, "single-host.xml", "0.25"), dir + "/spy.log");
  wait_for_first_report(lines);
  std::vector<std::string> args = launch_args("realtime", dir + "/up", "single-host.xml", "4");
  args.insert(args.end(), {"--kill-wheel", "rl@1"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(120)), 0) << "see " << dir;
  spy.terminate();
  ASSERT_EQ(spy.wait(std::chrono::seconds(30)), 0) << "see " << dir << "/spy.log";

  const std::vector<nlohmann::json> reports = read_lines(lines);
  // Before the kill: all four alive; after it, while the others run on: rl lost, fl, fr, rr alive, and the
  // allocator (seen through the spy) allocates without rl.
  std::size_t all_four = reports.size();
  std::size_t rl_lost = reports.size();
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const auto& w = reports[i]["wheels"];
    const bool others = w["fl"]["alive"].get<bool>() && w["fr"]["alive"].get<bool>() && w["rr"]["alive"].get<bool>();
    if (all_four == reports.size() && others && w["rl"]["alive"].get<bool>()) {
      all_four = i;
    }
    if (all_four < i && others && !w["rl"]["alive"].get<bool>() && w["rl"]["lost"].get<bool>()) {
      rl_lost = i;
      break;
    }
  }
  ASSERT_LT(all_four, reports.size()) << "never saw four wheels alive; " << lines;
  ASSERT_LT(rl_lost, reports.size()) << "never saw rl lost with the others alive; " << lines;
  const auto& r = reports[rl_lost];
  EXPECT_EQ(r["wheels_alive"], "fl,fr,rr");
  EXPECT_EQ(r["wheels_alive_mask"], 0b1011U);
  EXPECT_EQ(r["wheels"]["rl"]["liveliness"], "lost") << "killed: still matched, lease expired";
  // Soon after (their own leases: 100 ms for ServiceStatus; the allocator declares the loss after one WheelState
  // lease too): rl's ServiceStatus writer is lost while wheel fl's is alive, and the allocator, seen through the
  // spy, allocates without rl.
  bool status_lost = false;
  bool allocator_without_rl = false;
  for (std::size_t i = rl_lost; i < reports.size(); ++i) {
    const auto& s = reports[i]["services"];
    status_lost = status_lost || (s["wheel/2"]["writer"] == "lost" && s["wheel/0"]["writer"] == "alive");
    allocator_without_rl = allocator_without_rl || (reports[i]["allocator"].is_object() &&
                                                    reports[i]["allocator"]["wheels_alive"] == "fl,fr,rr");
  }
  EXPECT_TRUE(status_lost) << lines;
  EXPECT_TRUE(allocator_without_rl) << lines;
}

TEST(SpyRun, BadOptionsAreRefusedWithExitCode2) {
  const std::string dir = temp_dir("spy-options");
  const std::vector<std::vector<std::string>> cases{{"--interval", "0"},
                                                    {"--interval", "fast"},
                                                    {"--duration", "-1"},
                                                    {"--topics", "status,wheels"},
                                                    {"--domain", "999"},
                                                    {"--dds-config", dir + "/no-such-file.xml"},
                                                    {"--output", dir + "/no-such-dir/spy.jsonl"},
                                                    {"--log-level", "loud"},
                                                    {"--no-such-option"},
                                                    {"extra-argument"}};
  for (const auto& extra : cases) {
    std::vector<std::string> args{bin("ev4wd-spy"), "--domain", std::to_string(private_domain()), "--duration", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string log = dir + "/bad.log";
    ProcessGroup p(args, log);
    EXPECT_EQ(p.wait(std::chrono::seconds(30)), 2) << extra[0];
    const std::string text = slurp(log);
    EXPECT_FALSE(text.empty()) << extra[0] << ": a message says why";
  }
  ProcessGroup help({bin("ev4wd-spy"), "--help"}, dir + "/help.log");
  EXPECT_EQ(help.wait(std::chrono::seconds(30)), 0);
  EXPECT_NE(slurp(dir + "/help.log").find("--json"), std::string::npos);
}

}  // namespace

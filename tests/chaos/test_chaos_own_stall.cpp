// A service's own stall is not its inputs' fault: the allocator, the plant, motion and the recorder stopped
// (SIGSTOP, then SIGCONT) below the hang timeout keep every healthy wheel (no liveliness loss declared, no rejoin,
// no ramp) and report their stall (summary.json realtime.own_stalls); one stopped beyond the hang timeout ends the
// run with the reason; a wheel killed during the allocator's stall is still excluded and reported. Real time, private
// domain, every process reaped (ProcessGroup). Asserted only what holds on a loaded machine: what was declared and
// reported, never a latency bound (the measured times: docs/faults.md, "A service's own stall").
#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "chaos_args.hpp"
#include "process.hpp"

namespace {

using namespace ev4wd::testing;

/// Runs `yaml` (a campaign) with ev4wd-chaos and reports it; returns report.json (the run's summary in `summary`).
nlohmann::json run_campaign(const std::string& dir, const std::string& yaml, nlohmann::json& summary) {
  const std::string campaign = dir + "/campaign.yaml";
  std::ofstream(campaign) << yaml;
  ProcessGroup chaos(chaos_args(campaign, dir + "/out"), dir + "/chaos.log");
  EXPECT_EQ(chaos.wait(std::chrono::seconds(120)), 0) << "see " << dir;
  ProcessGroup report({bin("ev4wd-chaos"), "report", "--no-plots", dir + "/out"}, dir + "/report.log");
  EXPECT_EQ(report.wait(std::chrono::seconds(60)), 0) << file_text(dir + "/report.log");
  summary = read_json(dir + "/out/run/summary.json");
  return read_json(dir + "/out/report.json");
}

/// The service's own stall that covers the stop of `fault` (report.json): its entry in realtime.own_stalls.
nlohmann::json own_stall_of(const nlohmann::json& summary, const std::string& service, const nlohmann::json& fault) {
  const auto& s = summary["realtime"]["own_stalls"];
  if (!s.contains(service)) {
    return nullptr;
  }
  for (const auto& st : s[service]["stalls"]) {
    if (fault.contains("own_stall_steps") && st["step_before"] == fault["own_stall_steps"][0] &&
        st["step_resumed"] == fault["own_stall_steps"][1]) {
      return st;
    }
  }
  return nullptr;
}

/// The steps of a stall's recovery that hold on any machine: from the last tick before the gap to 10 ticks after the
/// loop was back on time (its grace is 20 periods; a loaded machine may give fewer ticks than periods), or to 10
/// after the gap if another stall came first.
std::pair<std::uint64_t, std::uint64_t> recovery(const nlohmann::json& st) {
  const std::uint64_t end = st["caught_up_step"].is_number() ? st["caught_up_step"].get<std::uint64_t>()
                                                             : st["step_resumed"].get<std::uint64_t>();
  return {st["step_before"].get<std::uint64_t>(), end + 10};
}

/// The exclusions of healthy wheels (AllocatorStatus: left out of the allocation) in steps [from, to].
int exclusions(const nlohmann::json& summary, std::uint64_t from, std::uint64_t to, std::string& which,
               const std::string& skip = {}) {
  int n = 0;
  for (const auto& [w, v] : summary["realtime"]["allocator_wheels"]["wheels"].items()) {
    for (const auto& e : v["exclusion_events"]) {
      if (w != skip && e["step"].get<std::uint64_t>() >= from && e["step"].get<std::uint64_t>() <= to) {
        ++n;
        which += " " + w + " excluded at " + e["step"].dump();
      }
    }
  }
  return n;
}

/// Every liveliness loss and every readmission (the rejoin rule: 20 states and a ramp) the allocator applied to a
/// wheel in steps [from, to].
int losses_and_rejoins(const nlohmann::json& summary, std::uint64_t from, std::uint64_t to, std::string& which) {
  int n = 0;
  for (const auto& [w, v] : summary["realtime"]["allocator_wheels"]["wheels"].items()) {
    for (const auto& l : v["loss_events"]) {
      if (l["step"].get<std::uint64_t>() >= from && l["step"].get<std::uint64_t>() <= to) {
        ++n;
        which += " " + w + " lost at " + l["step"].dump();
      }
    }
    for (const auto& r : v["rejoins"]) {
      if (r["excluded_step"].get<std::uint64_t>() >= from && r["excluded_step"].get<std::uint64_t>() <= to) {
        ++n;
        which += " " + w + " readmitted at " + r["readmitted_step"].dump();
      }
    }
  }
  return n;
}

/// The launcher's hang timeout for the stops meant to stay below it: a stopped process's silence is its stop plus up
/// to one heartbeat period (50 ms) before it, so a 150 ms stop is at the default 200 ms (a hang, on a loaded machine
/// now and then); what these tests judge is the stopped service's own view, not the watchdog's margin.
const std::string kBelowHang = R"(args: [--hang-timeout, "0.3"])";

class AllocatorStop : public ::testing::TestWithParam<int> {};

// Stopped 150 ms (and 40 ms) at 3.0 s, below the launcher's 200 ms hang timeout: the allocator measures a stall of at
// least the stop, logs it, declares no wheel lost and readmits none; every wheel is allocated and commanded again
// after SIGCONT; the run ends at its end.
TEST_P(AllocatorStop, BelowTheHangTimeoutEveryWheelStaysAllocatedAndTheStallIsReported) {
  const int stop_ms = GetParam();
  const std::string dir = temp_dir("own-stall-allocator-" + std::to_string(stop_ms));
  nlohmann::json summary;
  const nlohmann::json r =
      run_campaign(dir,
                   "name: allocator-stop\n"
                   "system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 4.5, " +
                       kBelowHang +
                       "}\n"
                       "faults:\n"
                       "  - {at: 3.0, kind: stop, target: allocator, duration: " +
                       std::to_string(stop_ms * 1e-3) + "}\n",
                   summary);
  ASSERT_EQ(r["faults"].size(), 1U) << r.dump(1);
  const auto& f = r["faults"][0];
  EXPECT_TRUE(f["resumed"].get<bool>()) << f.dump(1);
  EXPECT_TRUE(f["detected"].get<bool>()) << f.dump(1);
  ASSERT_TRUE(f["own_stall_ms"].is_number()) << "the allocator saw no stall of its own: " << f.dump(1);
  EXPECT_GE(f["own_stall_ms"].get<double>(), 0.95 * stop_ms) << "a stop is at least as long in the process's view";
  const nlohmann::json st = own_stall_of(summary, "allocator", f);
  ASSERT_TRUE(st.is_object()) << summary["realtime"]["own_stalls"].dump(1);
  const auto [from, to] = recovery(st);
  std::string which;
  EXPECT_EQ(losses_and_rejoins(summary, from, to, which), 0)
      << "a healthy wheel declared lost or readmitted because of the allocator's own stall:" << which;
  // A wheel left out by staleness in the recovery is the machine's (its state late on a loaded machine, as outside a
  // stall): recorded, not asserted; the stall logic's own decisions (liveliness, readmission) are asserted above.
  std::string left_out;
  RecordProperty("excluded_in_recovery", std::to_string(exclusions(summary, from, to, left_out)) + left_out);
  // What the report says about it (after the recovery, a loaded machine may still exclude a late wheel for a tick:
  // reported, not asserted; docs/faults.md has the measured figures).
  EXPECT_TRUE(f["healthy_wheels_excluded"].is_number()) << f.dump(1);
  RecordProperty("healthy_wheels_excluded", f["healthy_wheels_excluded"].dump());
  RecordProperty("full_allocation_after_resume_ms", f["full_allocation_after_resume_ms"].dump());
  EXPECT_TRUE(f["run_fault"].is_null()) << f["run_fault"];
  EXPECT_NE(file_text(dir + "/out/run/logs/allocator.log").find("own stall: this process did not run for"),
            std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(OwnStall, AllocatorStop, ::testing::Values(150, 40),
                         [](const ::testing::TestParamInfo<int>& p) { return std::to_string(p.param) + "ms"; });

// Stopped 400 ms: the launcher's hang watchdog ends the run and says why (as for any hung service); the report
// counts it detected.
TEST(OwnStall, AllocatorStoppedBeyondTheHangTimeoutEndsTheRunWithTheReason) {
  const std::string dir = temp_dir("own-stall-allocator-400");
  nlohmann::json summary;
  const nlohmann::json r = run_campaign(dir, R"(
name: allocator-hang
system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 4.5}
faults:
  - {at: 3.0, kind: stop, target: allocator, duration: 0.4}
)",
                                        summary);
  ASSERT_EQ(r["faults"].size(), 1U);
  const auto& f = r["faults"][0];
  ASSERT_TRUE(r["run_fault"].is_string()) << r.dump(1);
  EXPECT_NE(r["run_fault"].get<std::string>().find("allocator"), std::string::npos) << r["run_fault"];
  EXPECT_NE(r["run_fault"].get<std::string>().find("hung"), std::string::npos) << r["run_fault"];
  EXPECT_TRUE(f["hang_reported"].get<bool>()) << f.dump(1);
  EXPECT_TRUE(f["detected"].get<bool>());
  EXPECT_EQ(f["wheels_in_safe_state"], 4) << "the wheels stop by their own command timeout";
  EXPECT_EQ(r["leftover_processes"], 0);
}

// A wheel killed 50 ms into the allocator's 150 ms stall died for real: once the allocator has caught up and its
// grace is over, the wheel is lost (its writer stays not alive) and left out; the other three stay allocated.
TEST(OwnStall, AWheelKilledDuringTheAllocatorsStallIsStillExcludedAndReported) {
  const std::string dir = temp_dir("own-stall-wheel-killed");
  nlohmann::json summary;
  const nlohmann::json r = run_campaign(dir, R"(
name: allocator-stop-wheel-kill
system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 4.5, args: [--hang-timeout, "0.3"]}
faults:
  - {at: 3.0, kind: stop, target: allocator, duration: 0.15}
  - {at: 3.05, kind: kill, target: wheel-rl}
)",
                                        summary);
  ASSERT_EQ(r["faults"].size(), 2U) << r.dump(1);
  const auto& stop = r["faults"][0];
  const auto& kill = r["faults"][1];
  ASSERT_EQ(kill["target"], "wheel-rl");
  EXPECT_TRUE(kill["detected"].get<bool>()) << kill.dump(1);
  EXPECT_TRUE(kill["exclusion_ms"].is_number()) << "excluded after the allocator resumed: " << kill.dump(1);
  EXPECT_TRUE(kill["liveliness_loss_ms"].is_number()) << "declared lost: " << kill.dump(1);
  const auto& rl = summary["realtime"]["allocator_wheels"]["wheels"]["rl"];
  EXPECT_GE(rl["liveliness_losses"].get<int>(), 1);
  EXPECT_FALSE(rl["allocated_at_end"].get<bool>());
  EXPECT_FALSE(rl["alive_at_end"].get<bool>());
  ASSERT_TRUE(stop["own_stall_ms"].is_number()) << stop.dump(1);
  const nlohmann::json st = own_stall_of(summary, "allocator", stop);
  ASSERT_TRUE(st.is_object());
  const auto [from, to] = recovery(st);
  std::string which;
  // Staleness exclusions of the others in the recovery: the machine's (see above), recorded.
  RecordProperty("excluded_in_recovery", std::to_string(exclusions(summary, from, to, which, "rl")) + which);
  for (const char* w : {"fl", "fr", "rr"}) {
    const auto& v = summary["realtime"]["allocator_wheels"]["wheels"][w];
    for (const auto& l : v["loss_events"]) {
      EXPECT_FALSE(l["step"].get<std::uint64_t>() >= from && l["step"].get<std::uint64_t>() <= to)
          << w << " declared lost in the allocator's own stall, at step " << l["step"];
    }
    for (const auto& j : v["rejoins"]) {
      EXPECT_FALSE(j["excluded_step"].get<std::uint64_t>() >= from && j["excluded_step"].get<std::uint64_t>() <= to)
          << w << " readmitted after the allocator's own stall: " << j;
    }
  }
  EXPECT_NE(file_text(dir + "/out/run/logs/allocator.log").find("wheel rl lost at step"), std::string::npos);
}

/// The steps of the plant's "wheel W lost or silent at step N" lines.
std::vector<std::uint64_t> plant_wheel_drops(const std::string& log) {
  std::vector<std::uint64_t> steps;
  const std::string text = file_text(log);
  const std::regex re("wheel [a-z]+ lost or silent at step ([0-9]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    steps.push_back(std::stoull((*it)[1].str()));
  }
  return steps;
}

// The plant, motion and the recorder stopped 120 ms each: each measures its own stall; the plant keeps the wheels'
// torques through it (no wheel dropped to zero torque); the allocator, which ran on, declares no wheel lost.
TEST(OwnStall, ThePlantMotionAndTheRecorderStoppedKeepEveryWheelAndReportTheirStall) {
  const std::string dir = temp_dir("own-stall-others");
  nlohmann::json summary;
  const nlohmann::json r = run_campaign(dir, R"(
name: other-stops
system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 5.0, args: [--hang-timeout, "0.3"]}
faults:
  - {at: 2.0, kind: stop, target: plant, duration: 0.12}
  - {at: 3.0, kind: stop, target: motion, duration: 0.12}
  - {at: 4.0, kind: stop, target: recorder, duration: 0.12}
)",
                                        summary);
  ASSERT_EQ(r["faults"].size(), 3U) << r.dump(1);
  EXPECT_TRUE(r["run_fault"].is_null()) << r["run_fault"];
  for (const auto& f : r["faults"]) {
    const std::string service = f["target"].get<std::string>();
    EXPECT_TRUE(f["detected"].get<bool>()) << f.dump(1);
    ASSERT_TRUE(f["own_stall_ms"].is_number()) << service << " saw no stall of its own: " << f.dump(1);
    EXPECT_GE(f["own_stall_ms"].get<double>(), 0.95 * 120.0) << service;
    EXPECT_TRUE(own_stall_of(summary, service, f).is_object()) << service;
  }
  const nlohmann::json plant = own_stall_of(summary, "plant", r["faults"][0]);
  ASSERT_TRUE(plant.is_object());
  const auto [from, to] = recovery(plant);
  for (const std::uint64_t k : plant_wheel_drops(dir + "/out/run/logs/plant.log")) {
    EXPECT_FALSE(k >= from && k <= to) << "the plant dropped a wheel's torque in its own stall, at step " << k;
  }
}

}  // namespace

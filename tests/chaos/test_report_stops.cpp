// ev4wd-chaos report on a stop of another service, from synthetic records (no processes): the stopped service's own
// stall is found by its stamps, the wheels' safe state is timed from the allocator's last status, a healthy wheel
// excluded after SIGCONT is counted (a wheel struck by its own fault is not), and full allocation is when the last
// wheel was allocated and commanded again.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "report.hpp"

namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kEpoch = 1'000'000 * kMs;
constexpr std::int64_t kStop = kEpoch + 3000 * kMs;    // SIGSTOP of the allocator at 3.0 s
constexpr std::int64_t kResume = kStop + 150 * kMs;    // SIGCONT 150 ms later
constexpr std::int64_t kLastStatus = kStop - 1 * kMs;  // the allocator's last AllocatorStatus before it

nlohmann::json event(const std::string& name, std::int64_t mono_ns, nlohmann::json more = nlohmann::json::object()) {
  more["event"] = name;
  more["mono_ns"] = mono_ns;
  more["run_s"] = static_cast<double>(mono_ns - kEpoch) * 1e-9;
  more["step"] = (mono_ns - kEpoch) / kMs;
  return more;
}

/// A campaign directory: the allocator stopped 150 ms, the wheels safe 6 ms after its last status and commanded
/// again 2 + w ms after SIGCONT, plus `extra` events; the allocator's own stall of 152 ms in summary.json.
std::string write_dir(const std::string& name, const std::vector<nlohmann::json>& extra,
                      const nlohmann::json& more_faults = nlohmann::json::array()) {
  const std::string dir = (fs::temp_directory_path() / ("ev4wd-report-stops-" + name)).string();
  fs::remove_all(dir);
  fs::create_directories(dir + "/run");
  nlohmann::json faults = nlohmann::json::array({{{"at_s", 3.0}, {"kind", "stop"}, {"target", "allocator"}}});
  for (const auto& f : more_faults) {
    faults.push_back(f);
  }
  std::ofstream(dir + "/campaign.json") << nlohmann::json{
      {"name", name},
      {"system", {{"scenario", "accel-lanechange-decel"}, {"strategy", "static-qp"}}},
      {"faults", faults}};
  std::ofstream(dir + "/chaos.json") << nlohmann::json{{"dt_s", 1e-3},
                                                       {"run_dir", dir + "/run"},
                                                       {"processes", nlohmann::json::array()},
                                                       {"leftover_processes", nlohmann::json::array()},
                                                       {"crashes", nlohmann::json::array()},
                                                       {"launcher_exit", "exit 0"}};
  std::vector<nlohmann::json> ev = {
      event("run_start", kEpoch, {{"epoch_mono_ns", kEpoch}, {"dt_s", 1e-3}}),
      event("inject", kStop, {{"index", 0}, {"fault", "stop"}, {"target", "allocator"}, {"pid", 42}}),
      event("resume", kResume, {{"index", 0}, {"fault", "stop"}, {"target", "allocator"}, {"pid", 42}})};
  const char* wheels[] = {"wheel-fl", "wheel-fr", "wheel-rl", "wheel-rr"};
  for (int w = 0; w < 4; ++w) {
    ev.push_back(event("wheel_safe_state", kLastStatus + 6 * kMs,
                       {{"target", wheels[w]}, {"last_allocator_status_stamp_ns", kLastStatus}}));
    ev.push_back(event("wheel_commanded", kResume + (2 + w) * kMs, {{"target", wheels[w]}}));
  }
  ev.insert(ev.end(), extra.begin(), extra.end());
  std::sort(ev.begin(), ev.end(), [](const auto& a, const auto& b) { return a["mono_ns"] < b["mono_ns"]; });
  std::ofstream log(dir + "/faults.jsonl");
  for (const auto& e : ev) {
    log << e.dump() << '\n';
  }
  nlohmann::json stall = {{"step_before", 2999},    {"step_resumed", 3000},          {"gap_ms", 152.0},
                          {"caught_up_step", 3180}, {"start_stamp_ns", kStop - kMs}, {"end_stamp_ns", kResume + kMs}};
  std::ofstream(dir + "/run/summary.json")
      << nlohmann::json{{"launcher", {{"run_fault", nullptr}, {"hangs", nlohmann::json::array()}}},
                        {"recorder", {{"complete", true}, {"steps_recorded", 4500}, {"steps_expected", 4500}}},
                        {"realtime",
                         {{"own_stalls", {{"allocator", {{"count", 1}, {"stalls", nlohmann::json::array({stall})}}}}},
                          {"allocator_wheels", {{"wheels", nlohmann::json::object()}}}}}};
  return dir;
}

ev4wd::chaos::ReportOptions no_plots() {
  ev4wd::chaos::ReportOptions o;
  o.plots = false;
  return o;
}

TEST(ChaosReportStops, AStopOfTheAllocatorWithEveryWheelBackIsJudged) {
  const nlohmann::json r = ev4wd::chaos::make_report(write_dir("clean", {}), no_plots());
  ASSERT_EQ(r["faults"].size(), 1U);
  const auto& f = r["faults"][0];
  EXPECT_TRUE(f["detected"].get<bool>());
  EXPECT_DOUBLE_EQ(f["own_stall_ms"].get<double>(), 152.0);
  EXPECT_EQ(f["own_stall_steps"], nlohmann::json::array({2999, 3000}));
  EXPECT_EQ(f["wheels_in_safe_state"], 4);
  EXPECT_NEAR(f["safe_state_after_last_command_ms"].get<double>(), 6.0, 1e-9);
  EXPECT_EQ(f["healthy_wheels_excluded"], 0);
  EXPECT_NEAR(f["full_allocation_after_resume_ms"].get<double>(), 5.0, 1e-9) << "rr, commanded again last";
  EXPECT_EQ(r["stops_of_other_services"], 1);
  EXPECT_EQ(r["healthy_wheels_excluded_by_other_stops"], 0);
}

TEST(ChaosReportStops, AHealthyWheelExcludedAfterSigcontIsCountedAndAKilledOneIsNot) {
  // fr left out 3 ms after SIGCONT and taken back 40 ms after it (the old readmission); rl killed during the stop
  const std::int64_t kill = kStop + 50 * kMs;
  const nlohmann::json r = ev4wd::chaos::make_report(
      write_dir("excluded",
                {event("inject", kill, {{"index", 1}, {"fault", "kill"}, {"target", "wheel-rl"}, {"pid", 43}}),
                 event("excluded", kResume + 3 * kMs, {{"target", "wheel-fr"}}),
                 event("readmitted", kResume + 40 * kMs, {{"target", "wheel-fr"}}),
                 event("excluded", kResume + 25 * kMs, {{"target", "wheel-rl"}})},
                nlohmann::json::array({{{"at_s", 3.05}, {"kind", "kill"}, {"target", "wheel-rl"}}})),
      no_plots());
  ASSERT_EQ(r["faults"].size(), 2U);
  const auto& f = r["faults"][0];
  EXPECT_EQ(f["healthy_wheels_excluded"], 1) << f.dump(1);
  EXPECT_EQ(f["healthy_wheel_exclusions"], 1);
  EXPECT_NEAR(f["full_allocation_after_resume_ms"].get<double>(), 40.0, 1e-9) << "fr back last";
  EXPECT_TRUE(r["faults"][1]["detected"].get<bool>()) << "the killed wheel: excluded";
}

TEST(ChaosReportStops, AWheelNeverBackLeavesFullAllocationUnknown) {
  const nlohmann::json r = ev4wd::chaos::make_report(
      write_dir("never", {event("excluded", kResume + 3 * kMs, {{"target", "wheel-fl"}})}), no_plots());
  const auto& f = r["faults"][0];
  EXPECT_EQ(f["healthy_wheels_excluded"], 1);
  EXPECT_TRUE(f["full_allocation_after_resume_ms"].is_null()) << f.dump(1);
}

}  // namespace

// A small synthetic campaign directory for the chaos report's tests (no processes): faults.jsonl, campaign.json,
// chaos.json, run/summary.json and run/trace.csv as ev4wd-chaos run and the launcher write them, with every kind of
// fault the report judges. Times in ms after the run's start (CLOCK_MONOTONIC epoch kEpoch).
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ev4wd::testing {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kEpoch = 1'000'000 * kMs;

inline std::int64_t at_ms(double ms) {
  return kEpoch + static_cast<std::int64_t>(ms * 1e6);
}

inline nlohmann::json fault_event(const std::string& name, std::int64_t mono_ns,
                                  nlohmann::json more = nlohmann::json::object()) {
  more["event"] = name;
  more["mono_ns"] = mono_ns;
  more["run_s"] = static_cast<double>(mono_ns - kEpoch) * 1e-9;
  more["step"] = (mono_ns - kEpoch) / kMs;
  return more;
}

/// The trace of the fixture: 6 s at 1 ms, straight on at 20 m/s (y = 0); between 1.5 and 1.6 s the yaw rate is off
/// its reference by 0.02 rad/s, the speed by 1 m/s, with 300 N / 40 N m unallocated and three wheels allocated.
struct FixtureTrace {
  static constexpr std::size_t kRows = 6000;
  static double yaw_err(double t) { return t >= 1.5 && t < 1.6 ? 0.02 : 0.001; }
  static double speed_err_m_s(double t) { return t >= 1.5 && t < 1.6 ? 1.0 : 0.0; }
  static double fx_un(double t) { return t >= 1.5 && t < 1.6 ? 300.0 : 0.0; }
  static double mz_un(double t) { return t >= 1.5 && t < 1.6 ? -40.0 : 0.0; }
  static double lat_dev(double t) { return t >= 1.5 && t < 1.6 ? 0.05 : 0.0; }
};

/// Writes the campaign into `dir` (replaced). Faults (index: kind target at ms; what follows):
///   0: restart wheel-fl at 1500; excluded 1503, liveliness lost 1510, new process 1600, taken back 1850;
///   1: derate wheel-rr at 2500; reported 2502;
///   2: torque-lost wheel-fr at 3000; reported 3001, excluded 3002, taken back 3400;
///   3: stop wheel-rl at 3500; excluded 3506, liveliness lost 3560, SIGCONT 3700, taken back 3800;
///   4: stop allocator at 4200 (last status 4199); wheels safe 4205, at zero torque 4300, SIGCONT 4350, commanded
///      4352 + w; its own stall 4199 .. 4351 (152 ms); fr excluded 4360, taken back 4380;
///   5: kill plant at 5000 (last status 4999); wheels safe 5006, at zero torque 5200 + w; the run ends "plant exited".
/// One bad line in faults.jsonl, one truncated row in the trace.
inline void write_campaign(const std::string& dir) {
  namespace fs = std::filesystem;
  fs::remove_all(dir);
  fs::create_directories(dir + "/run");
  std::ofstream(dir + "/campaign.json") << nlohmann::json{
      {"name", "fixture"},
      {"system", {{"scenario", "accel-lanechange-decel"}, {"strategy", "static-qp"}}},
      {"random_seed", 7},
      {"faults", nlohmann::json::array({{{"at_s", 1.5}, {"kind", "restart"}, {"target", "wheel-fl"}},
                                        {{"at_s", 2.5}, {"kind", "derate"}, {"target", "wheel-rr"}},
                                        {{"at_s", 3.0}, {"kind", "torque-lost"}, {"target", "wheel-fr"}},
                                        {{"at_s", 3.5}, {"kind", "stop"}, {"target", "wheel-rl"}},
                                        {{"at_s", 4.2}, {"kind", "stop"}, {"target", "allocator"}},
                                        {{"at_s", 5.0}, {"kind", "kill"}, {"target", "plant"}},
                                        {{"at_s", 5.5}, {"kind", "kill"}, {"target", "motion"}}})}};
  const nlohmann::json process_a = {{"service", "wheel-fl"},
                                    {"pid", 101},
                                    {"started_by_chaos", false},
                                    {"observed_s", 1.6},
                                    {"rss_kb_first", 9000},
                                    {"rss_kb_base", 9100},
                                    {"rss_kb_last", 9900},
                                    {"rss_growth_kb", 800},
                                    {"fd_first", 20},
                                    {"fd_last", 22},
                                    {"fd_growth", 2},
                                    {"growth_observed_s", 0.5},
                                    {"exit", "killed by ev4wd-chaos"}};
  const nlohmann::json process_b = {{"service", "allocator"},
                                    {"pid", 102},
                                    {"started_by_chaos", false},
                                    {"observed_s", 6.0},
                                    {"rss_kb_first", 20000},
                                    {"rss_kb_base", 20500},
                                    {"rss_kb_last", 20800},
                                    {"rss_growth_kb", 300},
                                    {"fd_first", 30},
                                    {"fd_last", 33},
                                    {"fd_growth", 3},
                                    {"growth_observed_s", 3.5}};
  const nlohmann::json process_c = {{"service", "wheel-fl"}, {"pid", 103},           {"started_by_chaos", true},
                                    {"observed_s", 4.4},     {"rss_kb_first", 9000}, {"rss_kb_base", 9050},
                                    {"rss_kb_last", 9450},   {"rss_growth_kb", 400}, {"fd_first", 20},
                                    {"fd_last", 21},         {"fd_growth", 1},       {"growth_observed_s", 2.0}};
  std::ofstream(dir + "/chaos.json") << nlohmann::json{
      {"dt_s", 1e-3},
      {"run_dir", dir + "/run"},
      {"processes", nlohmann::json::array({process_a, process_b, process_c})},
      {"leftover_processes", nlohmann::json::array()},
      {"crashes", nlohmann::json::array()},
      {"launcher_exit", "exit 1"},
      {"load_average", {{"start", 0.5}, {"end", 1.25}}}};

  auto inject = [](int index, const std::string& kind, const std::string& target, double ms) {
    return fault_event("inject", at_ms(ms), {{"index", index}, {"fault", kind}, {"target", target}, {"pid", 100}});
  };
  auto on = [](const std::string& name, const std::string& target, double ms) {
    return fault_event(name, at_ms(ms), {{"target", target}});
  };
  std::vector<nlohmann::json> ev = {
      fault_event("run_start", kEpoch, {{"epoch_mono_ns", kEpoch}, {"dt_s", 1e-3}}),
      inject(0, "restart", "wheel-fl", 1500),
      on("excluded", "wheel-fl", 1503),
      fault_event("restart", at_ms(1600), {{"index", 0}, {"target", "wheel-fl"}, {"pid", 103}}),
      on("readmitted", "wheel-fl", 1850),
      inject(1, "derate", "wheel-rr", 2500),
      on("wheel_reported", "wheel-rr", 2502),
      inject(2, "torque-lost", "wheel-fr", 3000),
      on("wheel_reported", "wheel-fr", 3001),
      on("excluded", "wheel-fr", 3002),
      on("readmitted", "wheel-fr", 3400),
      inject(3, "stop", "wheel-rl", 3500),
      on("excluded", "wheel-rl", 3506),
      fault_event("resume", at_ms(3700), {{"index", 3}, {"target", "wheel-rl"}}),
      on("readmitted", "wheel-rl", 3800),
      inject(4, "stop", "allocator", 4200),
      fault_event("resume", at_ms(4350), {{"index", 4}, {"target", "allocator"}}),
      on("excluded", "wheel-fr", 4360),
      on("readmitted", "wheel-fr", 4380),
      inject(5, "kill", "plant", 5000)};
  const char* wheels[] = {"wheel-fl", "wheel-fr", "wheel-rl", "wheel-rr"};
  for (int w = 0; w < 4; ++w) {
    ev.push_back(fault_event("wheel_safe_state", at_ms(4205),
                             {{"target", wheels[w]}, {"last_allocator_status_stamp_ns", at_ms(4199)}}));
    ev.push_back(on("wheel_zero_torque", wheels[w], 4300));
    ev.push_back(on("wheel_commanded", wheels[w], 4352 + w));
    ev.push_back(fault_event("wheel_safe_state", at_ms(5006),
                             {{"target", wheels[w]}, {"last_allocator_status_stamp_ns", at_ms(4999)}}));
    ev.push_back(on("wheel_zero_torque", wheels[w], 5200 + w));
  }
  std::stable_sort(ev.begin(), ev.end(), [](const auto& a, const auto& b) { return a["mono_ns"] < b["mono_ns"]; });
  {
    std::ofstream log(dir + "/faults.jsonl");
    for (std::size_t i = 0; i < ev.size(); ++i) {
      log << ev[i].dump() << '\n';
      if (i == 3) {
        log << "{\"event\": \"truncated\n";
      }
    }
  }
  const nlohmann::json stall = {
      {"step_before", 4199},    {"step_resumed", 4351},          {"gap_ms", 152.0},
      {"caught_up_step", 4400}, {"start_stamp_ns", at_ms(4199)}, {"end_stamp_ns", at_ms(4351)}};
  const nlohmann::json short_stall = {
      {"step_before", 4300},    {"step_resumed", 4312},          {"gap_ms", 12.0},
      {"caught_up_step", 4320}, {"start_stamp_ns", at_ms(4300)}, {"end_stamp_ns", at_ms(4312)}};
  nlohmann::json wheels_view = nlohmann::json::object();
  wheels_view["fl"] = {{"loss_events", nlohmann::json::array({{{"step", 1510}, {"stamp_ns", at_ms(1510)}}})}};
  wheels_view["rl"] = {{"loss_events", nlohmann::json::array({{{"step", 3560}, {"stamp_ns", at_ms(3560)}}})}};
  wheels_view["fr"] = nlohmann::json::object();
  std::ofstream(dir + "/run/summary.json") << nlohmann::json{
      {"launcher", {{"run_fault", "plant exited"}, {"hangs", nlohmann::json::array()}}},
      {"recorder",
       {{"complete", false}, {"steps_recorded", 6000}, {"steps_expected", 6000}, {"samples_out_of_order", 0}}},
      {"realtime",
       {{"own_stalls", {{"allocator", {{"count", 2}, {"stalls", nlohmann::json::array({short_stall, stall})}}}}},
        {"allocator_wheels", {{"wheels", wheels_view}}}}}};

  std::ofstream trace(dir + "/run/trace.csv");
  trace << "t_s,x_m,y_m,vx_m_s,vx_ref_m_s,yaw_rate_rad_s,yaw_rate_ref_rad_s,fx_unallocated_n,mz_unallocated_nm,"
           "wheels_allocated\n";
  for (std::size_t i = 0; i < FixtureTrace::kRows; ++i) {
    const double t = 1e-3 * static_cast<double>(i);
    const int alloc = t >= 1.5 && t < 1.6 ? 14 : 15;
    trace << t << ',' << 20.0 * t << ',' << FixtureTrace::lat_dev(t) << ',' << 20.0 - FixtureTrace::speed_err_m_s(t)
          << ',' << 20.0 << ',' << FixtureTrace::yaw_err(t) << ',' << 0.0 << ',' << FixtureTrace::fx_un(t) << ','
          << FixtureTrace::mz_un(t) << ',' << alloc << '\n';
    if (i == 10) {
      trace << "0.0105,0.21,\n";
    }
  }
}

}  // namespace ev4wd::testing

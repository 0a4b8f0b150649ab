// ev4wd-chaos against the real system (real time, private domain, every process reaped by PID or by the process
// group, also when an assertion fails). What is asserted holds on a loaded machine: that every fault was sent and
// logged with its clocks, that the system noticed each (exclusion, the wheel's own report), that restarts and hangs
// were taken back, that nothing was left running and the record is complete, and the physics of the self-reported
// faults in the trace (a wheel without torque rolls free; a stuck one holds its torque). No latency bound is
// asserted (benchmarks: docs/faults.md).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>

#include "chaos_args.hpp"
#include "control/wheel_fault.hpp"
#include "process.hpp"

namespace {

using namespace ev4wd::testing;

std::vector<nlohmann::json> read_lines(const std::string& path) {
  std::ifstream f(path);
  std::vector<nlohmann::json> out;
  for (std::string line; std::getline(f, line);) {
    out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

std::string write_campaign(const std::string& dir, const std::string& yaml) {
  const std::string p = dir + "/campaign.yaml";
  std::ofstream(p) << yaml;
  return p;
}

const nlohmann::json* first(const std::vector<nlohmann::json>& ev, const std::string& event, const std::string& target,
                            int64_t after_ns) {
  for (const auto& e : ev) {
    if (e["event"] == event && e.value("target", "") == target && e["mono_ns"].get<int64_t>() >= after_ns) {
      return &e;
    }
  }
  return nullptr;
}

// One fault of each kind in one 8.5 s run: logged, noticed, taken back; the report says so.
TEST(ChaosLive, ACampaignWithEveryFaultKindIsLoggedNoticedAndReported) {
  const std::string dir = temp_dir("chaos-every-kind");
  const std::string campaign = write_campaign(dir, R"(
name: every-kind
system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 8.5}
faults:
  - {at: 1.0, kind: kill, target: wheel-fl}
  - {at: 2.0, kind: restart, target: wheel-fr, delay: 0.3}
  - {at: 3.5, kind: stop, target: wheel-rl, duration: 0.15}
  - {at: 4.5, kind: torque-lost, target: wheel-rr, duration: 0.8}
  - {at: 6.0, kind: torque-stuck, target: wheel-fr, duration: 0.6}
  - {at: 7.0, kind: derate, target: wheel-rl, fraction: 0.4, duration: 0.6}
  - {at: 8.0, kind: term, target: wheel-rr}
)");
  ProcessGroup chaos(chaos_args(campaign, dir + "/out"), dir + "/chaos.log");
  const int rc = chaos.wait(std::chrono::seconds(120));
  ASSERT_EQ(rc, 0) << "see " << dir;
  const auto ev = read_lines(dir + "/out/faults.jsonl");
  const auto start = std::find_if(ev.begin(), ev.end(), [](const auto& e) { return e["event"] == "run_start"; });
  ASSERT_NE(start, ev.end());
  const double dt = (*start)["dt_s"].get<double>();
  std::set<std::string> kinds;
  for (const auto& e : ev) {
    if (e["event"] != "inject") {
      continue;
    }
    kinds.insert(e["fault"].get<std::string>());
    // the log's entries: fault, target, PID, wall and run time, step, aligned with trace.csv (t_s = step dt)
    EXPECT_GT(e["pid"].get<int>(), 0);
    EXPECT_TRUE(e["wall_time"].is_string());
    const double run_s = e["run_s"].get<double>();
    EXPECT_NEAR(run_s, e["at_s"].get<double>(), 0.5) << e.dump();
    EXPECT_EQ(e["step"].get<std::int64_t>(), static_cast<std::int64_t>(std::floor(run_s / dt)));
  }
  EXPECT_EQ(kinds.size(), 7U);

  ProcessGroup report({bin("ev4wd-chaos"), "report", dir + "/out"}, dir + "/report.log");
  ASSERT_EQ(report.wait(std::chrono::seconds(60)), 0) << file_text(dir + "/report.log");
  const auto r = read_json(dir + "/out/report.json");
  EXPECT_EQ(r["faults_injected"], 7);
  EXPECT_EQ(r["wheel_faults_detected"], 7) << r.dump(1);
  EXPECT_EQ(r["rejoined"], r["restarts_and_stops"]);
  EXPECT_EQ(r["restarts_and_stops"], 2);
  EXPECT_EQ(r["leftover_processes"], 0);
  EXPECT_EQ(r["crashes"], 0);
  EXPECT_EQ(r["incomplete_records"], 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/report.md"));
  const std::string md = file_text(dir + "/out/report.md");
  EXPECT_NE(md.find("| 3 | torque-lost | wheel-rr |"), std::string::npos) << md;
  for (const auto& f : r["faults"]) {
    const std::string k = f["fault"].get<std::string>();
    if (k == "kill" || k == "restart" || k == "stop") {
      EXPECT_TRUE(f["exclusion_ms"].is_number()) << f.dump();
      EXPECT_TRUE(f["liveliness_loss_ms"].is_number()) << f.dump();
      EXPECT_LT(f["exclusion_ms"].get<double>(), f["liveliness_loss_ms"].get<double>()) << "staleness first";
    }
    if (k == "torque-lost" || k == "torque-stuck" || k == "derate") {
      EXPECT_TRUE(f["reported_ms"].is_number()) << f.dump();
      EXPECT_TRUE(f["liveliness_loss_ms"].is_null()) << "a self-reported fault keeps the process alive";
    }
  }

  // The trace: a wheel that lost its torque gives none and rolls free; a stuck one holds its torque while the
  // others are reallocated; the derated wheel reports 40 %.
  const auto tr = read_trace(dir + "/out/run/trace.csv");
  const auto& t = tr.at("t_s");
  auto at = [&](double s) { return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), s) - t.begin()); };
  const auto* lost = first(ev, "wheel_reported", "wheel-rr", 0);
  ASSERT_NE(lost, nullptr);
  const double t_lost = (*lost)["run_s"].get<double>();
  for (std::size_t i = at(t_lost + 0.05); i < at(t_lost + 0.7); ++i) {
    EXPECT_LT(std::abs(tr.at("torque_nm_rr")[i]), 0.5) << "t " << t[i];
    EXPECT_LT(std::abs(tr.at("kappa_rr")[i]), 0.01) << "free rolling, t " << t[i];
  }
  const auto* stuck = first(ev, "wheel_reported", "wheel-fr", (*lost)["mono_ns"].get<int64_t>());
  ASSERT_NE(stuck, nullptr);
  const double t_stuck = (*stuck)["run_s"].get<double>();
  const double held = tr.at("torque_nm_fr")[at(t_stuck + 0.02)];
  for (std::size_t i = at(t_stuck + 0.02); i < at(t_stuck + 0.5); ++i) {
    EXPECT_NEAR(tr.at("torque_nm_fr")[i], held, 0.02 * std::abs(held) + 0.5) << "t " << t[i];
  }
  // allocated as a known disturbance: the allocator plans the stuck torque for it (as zero, it would plan 0)
  for (std::size_t i = at(t_stuck + 0.05); i < at(t_stuck + 0.5); ++i) {
    EXPECT_NEAR(tr.at("torque_planned_nm_fr")[i], held, 0.02 * std::abs(held) + 0.5) << "t " << t[i];
  }
  const auto* derate = first(ev, "wheel_reported", "wheel-rl", (*stuck)["mono_ns"].get<int64_t>());
  ASSERT_NE(derate, nullptr);
  EXPECT_DOUBLE_EQ(ev4wd::derate_fraction((*derate)["health"].get<std::uint32_t>()), 0.4);
}

// The allocator killed: every wheel goes to zero torque by its own command timeout, the launcher ends the run
// with a named reason, the report counts the wheels at zero torque.
TEST(ChaosLive, AllocatorKilledWheelsGoToZeroTorqueAndTheRunEndsWithAReason) {
  const std::string dir = temp_dir("chaos-allocator");
  const std::string campaign = write_campaign(dir, R"(
name: allocator-kill
system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 4}
faults:
  - {at: 1.5, kind: kill, target: allocator}
)");
  ProcessGroup chaos(chaos_args(campaign, dir + "/out"), dir + "/chaos.log");
  ASSERT_EQ(chaos.wait(std::chrono::seconds(120)), 0) << "see " << dir;
  ProcessGroup report({bin("ev4wd-chaos"), "report", "--no-plots", dir + "/out"}, dir + "/report.log");
  ASSERT_EQ(report.wait(std::chrono::seconds(60)), 0) << file_text(dir + "/report.log");
  const auto r = read_json(dir + "/out/report.json");
  ASSERT_EQ(r["faults"].size(), 1U);
  const auto& f = r["faults"][0];
  EXPECT_EQ(f["wheels_at_zero_torque"], 4) << f.dump();
  EXPECT_TRUE(f["zero_torque_after_last_command_ms"].is_number());
  ASSERT_TRUE(r["run_fault"].is_string()) << r.dump(1);
  EXPECT_NE(r["run_fault"].get<std::string>().find("allocator"), std::string::npos) << r["run_fault"];
  EXPECT_EQ(r["leftover_processes"], 0);
  EXPECT_EQ(r["crashes"], 0);
}

// Another system already on the domain: the launcher ev4wd-chaos starts refuses it (busy), and ev4wd-chaos, which
// hears the other system's ServiceStatus and RunControl, strikes none of its processes (they are not in its process
// group): the other run completes as if nothing had happened.
TEST(ChaosLive, AnotherSystemOnTheDomainIsNeverStruck) {
  const std::string dir = temp_dir("chaos-foreign");
  ProcessGroup other(
      launcher_args("realtime", "accel-lanechange-decel", "static-qp", "6", dir + "/other", "single-host.xml"),
      dir + "/other.log");
  ASSERT_TRUE(wait_for_log(dir + "/other.log", "all services READY", std::chrono::seconds(60))) << "see " << dir;
  const std::string campaign = write_campaign(dir, R"(
name: foreign
system: {scenario: accel-lanechange-decel, strategy: static-qp, duration: 3}
faults:
  - {at: 0.5, kind: stop, target: allocator, duration: 0.1}
  - {at: 1.0, kind: kill, target: wheel-fl}
)");
  ProcessGroup chaos(chaos_args(campaign, dir + "/out"), dir + "/chaos.log");
  chaos.wait(std::chrono::seconds(120));
  EXPECT_EQ(other.wait(std::chrono::seconds(60)), 0) << "the other system's run: see " << dir;
  for (const auto& e : read_lines(dir + "/out/faults.jsonl")) {
    EXPECT_NE(e["event"], "inject") << e.dump();
  }
  const auto c = read_json(dir + "/out/chaos.json");
  EXPECT_TRUE(c["leftover_processes"].empty()) << c["leftover_processes"];
  const auto s = read_json(dir + "/other/summary.json");
  EXPECT_TRUE(s["launcher"]["run_fault"].is_null()) << s["launcher"]["run_fault"];
  EXPECT_TRUE(s["realtime"]["allocator_wheels"]["wheels"]["fl"]["alive_at_end"].get<bool>()) << "fl was not killed";
}

}  // namespace

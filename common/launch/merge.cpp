// The launcher's merge phase: summary.json as the recorder wrote it, completed with what only the launcher knows
// ("strategy_diagnostics", "launcher", "security", "transport", "fault_injection", "realtime"), or, when the
// recorder wrote none, the launcher's own summary that claims nothing it does not hold (docs/summary-json.md).
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "launch/run.hpp"
#include "rt/loop_budget.hpp"
#include "sim/summary.hpp"

namespace ev4wd::launch {
namespace {

namespace fs = std::filesystem;
using namespace ev4wd::svc;

/// Real time: the steps where the record's energy balance broke (recorder.energy_balance_worst_steps) and the own
/// stalls of any service there (realtime.own_stalls: from the last tick before the gap to the end of its catch-up),
/// added to each of those bins ("own_stalls": [{service, gap_ms, step_before, step_resumed}]) and, when the record
/// is incomplete, named in its warning.
void name_stalls_where_the_balance_broke(nlohmann::json& j) {
  if (!j.contains("recorder") || !j["recorder"].contains("energy_balance_worst_steps") ||
      !j["realtime"].contains("own_stalls")) {
    return;
  }
  std::string named;
  for (auto& bin : j["recorder"]["energy_balance_worst_steps"]) {
    const std::uint64_t first = bin["first_step"].get<std::uint64_t>();
    const std::uint64_t last = bin["last_step"].get<std::uint64_t>();
    nlohmann::json here = nlohmann::json::array();
    for (const auto& [service, o] : j["realtime"]["own_stalls"].items()) {
      for (const auto& st : o["stalls"]) {
        const std::uint64_t a = st["step_before"].get<std::uint64_t>();
        const std::uint64_t b = st["caught_up_step"].is_number() ? st["caught_up_step"].get<std::uint64_t>()
                                                                 : st["step_resumed"].get<std::uint64_t>();
        if (a <= last && b >= first) {
          here.push_back({{"service", service},
                          {"gap_ms", st["gap_ms"]},
                          {"step_before", st["step_before"]},
                          {"step_resumed", st["step_resumed"]}});
          named += fmt::format("{}{} {:.1f} ms at steps {}-{}", named.empty() ? "" : ", ", service,
                               st["gap_ms"].get<double>(), a, st["step_resumed"].get<std::uint64_t>());
        }
      }
    }
    bin["own_stalls"] = here;
  }
  if (j.contains("warning") && j["warning"].is_string() && !named.empty()) {
    j["warning"] = j["warning"].get<std::string>() + "; own stalls of services in those steps: " + named;
  }
}

/// summary.json "fault_injection" (docs/summary-json.md): per kill when it happened, when the allocator left the
/// wheel out of the allocation and declared it lost (its own stamps, same CLOCK_MONOTONIC), how many steps ran with
/// how many wheels.
nlohmann::json fault_injection_json(const std::vector<Kill>& kills, const std::vector<Child>& children,
                                    const nlohmann::json& losses, const nlohmann::json& summary, int64_t epoch_ns,
                                    double ts_s, bool lock, bool others_ok, const std::string& lockstep_fault) {
  auto t_of = [&](int64_t ns) { return static_cast<double>(ns - epoch_ns) * 1e-9; };
  nlohmann::json out;
  out["kills"] = nlohmann::json::array();
  for (const Kill& k : kills) {
    const std::string w(kWheelNames[k.wheel]);
    const Child& c = children[k.child];
    nlohmann::json e = {
        {"wheel", w}, {"process", c.name}, {"pid", c.process.pid()}, {"at_s", k.at_s}, {"done", k.done}};
    if (k.done) {
      e["killed_at_s"] = t_of(k.killed_ns);  // lockstep: wall seconds after RUN_START (steps do not follow time)
      if (!lock) {
        e["killed_at_step"] = static_cast<std::uint64_t>(std::max(0.0, std::floor(t_of(k.killed_ns) / ts_s)));
      }
      e["exit"] = describe(c);
    }
    const nlohmann::json* a = nullptr;
    if (losses.contains("wheels") && losses["wheels"].contains(w)) {
      a = &losses["wheels"][w];
    }
    if (a != nullptr && k.done) {
      e["declared_dead"] = a->contains("lost_step");
      if (a->contains("lost_step")) {
        const int64_t ns = (*a)["lost_stamp_ns"].get<int64_t>();
        e["declared_dead_at_step"] = (*a)["lost_step"];
        e["declared_dead_at_s"] = t_of(ns);
        e["detection_latency_ms"] = static_cast<double>(ns - k.killed_ns) * 1e-6;
      }
      if (a->contains("excluded_since_step")) {
        const int64_t ns = (*a)["excluded_since_stamp_ns"].get<int64_t>();
        e["excluded_at_step"] = (*a)["excluded_since_step"];
        e["excluded_at_s"] = t_of(ns);
        e["exclusion_latency_ms"] = static_cast<double>(ns - k.killed_ns) * 1e-6;
      }
      e["alive_at_end"] = (*a)["alive_at_end"];
      e["allocated_at_end"] = (*a)["allocated_at_end"];
      e["steps_excluded"] = (*a)["ticks_excluded"];
    }
    if (summary.contains("recorder") && summary["recorder"].contains("wheel_steps_lost") &&
        summary["recorder"]["wheel_steps_lost"].contains(w)) {
      e["steps_recorded_without_it"] = summary["recorder"]["wheel_steps_lost"][w]["steps"];
    }
    out["kills"].push_back(e);
  }
  if (losses.contains("ticks_by_wheels_allocated")) {
    out["steps_by_wheels_allocated"] = losses["ticks_by_wheels_allocated"];
    out["steps_with_3_wheels"] = losses["ticks_by_wheels_allocated"]["3"];
  }
  out["others_exited_cleanly"] = others_ok;
  if (!lockstep_fault.empty()) {
    out["lockstep_fault"] = lockstep_fault;
  }
  return out;
}

/// summary.json "security" (docs/summary-json.md): whether the run was secured, and the protection its governance
/// document (the signed one every participant loaded) gives the wheel topics.
nlohmann::json security_json(const std::string& dir) {
  if (dir.empty()) {
    return {{"secured", false}, {"pki", nullptr}, {"wheel_topic_protection", nullptr}};
  }
  std::ifstream f(dir + "/governance.p7s");
  std::string text;
  for (std::string line; std::getline(f, line);) {
    text += line;
  }
  std::string protection = "unknown";
  const std::size_t rule = text.find("<topic_expression>ev4wd_WheelState</topic_expression>");
  const std::string open = "<metadata_protection_kind>";
  const std::size_t at = rule == std::string::npos ? rule : text.find(open, rule);
  if (at != std::string::npos) {
    const std::size_t end = text.find('<', at + open.size());
    protection = text.substr(at + open.size(), end == std::string::npos ? 0 : end - at - open.size());
  }
  return {{"secured", true}, {"pki", dir}, {"wheel_topic_protection", protection}};
}

/// The recorder died (or never finished): a summary of what the launcher knows, so that the record never claims
/// more than it holds (docs/summary-json.md, "no record").
void write_no_record_summary(Run& run, const std::string& summary_path) {
  const Child* rec = nullptr;
  for (const Child& c : run.children) {
    rec = c.name == "recorder" ? &c : rec;
  }
  nlohmann::json j;
  j["scenario"] = run.cfg.maneuver.name;
  j["strategy"] = run.opt.service.strategy;
  j["mode"] = run.lock ? "distributed-lockstep" : "distributed-realtime";
  j["steps"] = nullptr;
  j["energy_kj"] = nullptr;
  j["recorder"] = {{"complete", false},
                   {"steps_expected", run.steps},
                   {"exit", rec == nullptr ? std::string("not started") : describe(*rec)}};
  j["warning"] = fmt::format("NO RECORD: the recorder wrote no summary ({}); every figure is missing",
                             rec == nullptr ? std::string("not started") : describe(*rec));
  spdlog::error("{}: writing the launcher's summary", j["warning"].get<std::string>());
  write_json_file(summary_path, j);
  run.rc = 1;
}

/// summary.json "realtime": the wheels' statistics, the allocator's wheel losses and every service's real-time
/// report, merged.
void merge_realtime(Run& run, nlohmann::json& j, const nlohmann::json& losses) {
  nlohmann::json rt;
  for (const auto& entry : fs::directory_iterator(run.logs)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind("rt-wheel-", 0) == 0) {
      std::ifstream f(entry.path());
      nlohmann::json w;
      f >> w;
      for (auto& [wk, wv] : w.items()) {
        rt["wheels"][wk] = wv;
      }
    }
  }
  double p50 = 0, p99 = 0, mx = 0;
  std::uint64_t misses = 0, n_steps = 0;
  for (auto& [wk, wv] : rt["wheels"].items()) {
    p50 = std::max(p50, wv["latency_us"]["p50"].get<double>());
    p99 = std::max(p99, wv["latency_us"]["p99"].get<double>());
    mx = std::max(mx, wv["latency_us"]["max"].get<double>());
    misses += wv["deadline_misses"].get<std::uint64_t>();
    n_steps += wv["steps"].get<std::uint64_t>();
  }
  if (n_steps > 0) {
    rt["worst_wheel_latency_us"] = {{"p50", p50}, {"p99", p99}, {"max", mx}};
    rt["deadline_misses"] = misses;
    rt["deadline_miss_rate"] = static_cast<double>(misses) / static_cast<double>(n_steps);
  } else {
    // No wheel wrote statistics for this launcher (--attach: the wheels were not started with its
    // --stats-file; their logs have the figures): unknown, not zero.
    rt["worst_wheel_latency_us"] = {{"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
    rt["deadline_misses"] = nullptr;
    rt["deadline_miss_rate"] = nullptr;
  }
  if (!losses.is_null()) {
    rt["allocator_wheels"] = losses;
  }
  // Every service's real-time report (scheduling asked and granted, page faults and context switches of the
  // loop, its part of the loop budget): merged, one histogram per hop over every process that measures it.
  std::vector<nlohmann::json> reports;
  for (const auto& entry : fs::directory_iterator(run.logs)) {
    if (entry.path().filename().string().rfind("rt-report-", 0) == 0) {
      std::ifstream f(entry.path());
      reports.push_back(nlohmann::json::parse(f));
    }
  }
  std::sort(reports.begin(), reports.end(),
            [](const nlohmann::json& a, const nlohmann::json& b) { return a["service"] < b["service"]; });
  const nlohmann::json merged = ::ev4wd::rt::merge_realtime_reports(reports);
  rt["scheduling"] = merged["scheduling"];
  rt["resources"] = merged["resources"];
  rt["loop_budget"] = merged["loop_budget"];
  rt["own_stalls"] = merged["own_stalls"];
  j["realtime"] = rt;
  name_stalls_where_the_balance_broke(j);
  if (n_steps > 0) {
    spdlog::info(
        "real time: loop latency (worst wheel) p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us; deadline "
        "misses {} ({:.3f} %)",
        p50, p99, mx, misses, 100.0 * j["realtime"]["deadline_miss_rate"].get<double>());
  } else {
    spdlog::warn("real time: no wheel statistics (latency, deadline misses: see the wheels' logs)");
  }
}

bool any_killed(const Run& run) {
  return std::any_of(run.kills.begin(), run.kills.end(), [](const Kill& k) { return k.done; });
}

}  // namespace

void merge(Run& run) {
  const LaunchOptions& l = run.opt;
  const std::string& logs = run.logs;
  const double total_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.t_launch).count();
  const std::string summary_path = l.out_dir + "/summary.json";
  if (!fs::exists(summary_path) && !l.no_recorder) {
    write_no_record_summary(run, summary_path);
  }
  if (!fs::exists(summary_path)) {
    if (l.no_recorder) {
      spdlog::info("run {:.2f} s wall ({} steps, no recorder), total {:.2f} s", run.run_wall_s, run.steps,
                   total_wall_s);
    } else {
      spdlog::error("no summary.json was written");
      run.rc = 1;
    }
    return;
  }
  try {
    nlohmann::json j;
    {
      std::ifstream f(summary_path);
      f >> j;
    }
    j["strategy_diagnostics"] = nlohmann::json::object();
    if (fs::exists(logs + "/allocator-diagnostics.json")) {
      std::ifstream df(logs + "/allocator-diagnostics.json");
      df >> j["strategy_diagnostics"];
    }
    j["launcher"] = {{"processes", run.children.size()},
                     {"attached", l.attach},
                     {"hosted_wheels", l.hosted},
                     {"one_writer", l.one_writer},
                     {"domain", l.service.domain_id},
                     {"run_wall_s", run.run_wall_s},
                     {"total_wall_s", total_wall_s},
                     {"all_exited_cleanly", run.rc == 0 && !any_killed(run)},
                     {"run_id", fmt::format("{:016x}", run.run_id)},
                     {"run_fault", run.run_fault.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.run_fault)},
                     {"rejoins", run.rejoins},
                     {"hangs", run.hangs},
                     {"foreign_status_samples", run.foreign_status},
                     {"ready_s", run.ready_s}};
    j["security"] = security_json(l.service.security_dir);
    j["transport"] = {
        {"requested", run.transport_requested},
        {"used", l.service.transport},
        {"roudi", run.transport_note.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.transport_note)}};
    nlohmann::json losses;
    if (fs::exists(logs + "/allocator-wheels.json")) {
      std::ifstream lf(logs + "/allocator-wheels.json");
      lf >> losses;
    }
    nlohmann::json exits = nlohmann::json::array();
    for (const Child& c : run.children) {
      if (c.tolerated) {
        const double at_s = static_cast<double>(c.exited_ns - run.epoch_ns) * 1e-9;
        exits.push_back({{"process", c.name},
                         {"pid", c.process.pid()},
                         {"exit", describe(c)},
                         {"seen_at_s", at_s},
                         {"seen_at_step", static_cast<std::uint64_t>(std::max(0.0, std::floor(at_s / run.cfg.ts_s)))}});
      }
    }
    j["launcher"]["wheel_exits"] = exits;
    if (!run.kills.empty()) {
      j["fault_injection"] = fault_injection_json(run.kills, run.children, losses, j, run.epoch_ns, run.cfg.ts_s,
                                                  run.lock, run.rc == 0, run.lockstep_fault);
    }
    if (!run.lock) {
      merge_realtime(run, j, losses);
    }
    write_json_file(summary_path, j);
    if (j["energy_kj"].is_number() && j.contains("tracking_sse")) {
      spdlog::info(
          "energy {:.6f} kJ, tracking sse vx {:.9g}, yaw rate {:.9g}; run {:.2f} s wall ({} steps), total "
          "{:.2f} s",
          j["energy_kj"].get<double>(), j["tracking_sse"]["vx"].get<double>(),
          j["tracking_sse"]["yaw_rate"].get<double>(), run.run_wall_s, j["steps"].get<std::uint64_t>(), total_wall_s);
    }
    spdlog::info("wrote {}", summary_path);
    if (l.print) {
      std::cout << j.dump(2) << '\n';
    }
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", summary_path, e.what());
    run.rc = 1;
  }
}

int finish(Run& run) {
  spdlog::info("{}", run.rc != 0       ? "FAILED"
                     : any_killed(run) ? "all processes exited cleanly but the wheels killed by fault injection"
                                       : "all processes exited cleanly");
  if (run.roudi != nullptr) {
    run.control.reset();
    spdlog::info("{}", run.roudi->release());
  }
  return run.rc;
}

}  // namespace ev4wd::launch

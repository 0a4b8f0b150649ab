#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "campaign.hpp"
#include "runtime/options.hpp"
#include "sim/summary.hpp"

namespace ev4wd::chaos {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// ISO 26262's fault tolerant time interval of a torque fault on a vehicle: of the order of 100 ms (docs/faults.md).
constexpr double kFttiMs = 100.0;
/// A stop of another service: an exclusion of a wheel up to this long after SIGCONT is the stop's (the consumer's
/// own-stall grace is 20 periods after it caught up).
constexpr double kStopJudgedMs = 200.0;
/// The wheels' command timeout as ev4wd-chaos starts them (ev4wd-wheel --command-timeout, its default).
constexpr double kCommandTimeoutPeriods = 5.0;

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) {
    throw std::runtime_error(path + ": missing");
  }
  nlohmann::json j;
  try {
    f >> j;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  return j;
}

struct Trace {
  std::map<std::string, std::vector<double>> cols;
  std::size_t rows = 0;
  std::size_t bad_rows = 0;
  [[nodiscard]] const std::vector<double>* col(const std::string& n) const {
    auto it = cols.find(n);
    return it == cols.end() ? nullptr : &it->second;
  }
};

Trace read_trace(const std::string& path) {
  Trace t;
  std::ifstream f(path);
  if (!f) {
    return t;
  }
  std::string line;
  std::vector<std::string> names;
  if (std::getline(f, line)) {
    std::stringstream ss(line);
    for (std::string n; std::getline(ss, n, ',');) {
      names.push_back(n);
    }
  }
  std::vector<std::vector<double>*> dst;
  for (const auto& n : names) {
    dst.push_back(&t.cols[n]);
  }
  std::vector<double> row(names.size());
  while (std::getline(f, line)) {
    std::size_t i = 0;
    const char* p = line.c_str();
    char* end = nullptr;
    for (; i < names.size(); ++i) {
      row[i] = std::strtod(p, &end);
      if (end == p) {
        break;
      }
      p = *end == ',' ? end + 1 : end;
    }
    if (i != names.size()) {
      ++t.bad_rows;  // a truncated or malformed row (an incomplete record)
      continue;
    }
    for (i = 0; i < names.size(); ++i) {
      dst[i]->push_back(row[i]);
    }
    ++t.rows;
  }
  return t;
}

double ms(int64_t a, int64_t b) {
  return static_cast<double>(a - b) * 1e-6;
}

std::string fmt_num(double v, int prec = 1) {
  if (!std::isfinite(v)) {
    return "-";
  }
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v;
  return s.str();
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

struct Peaks {
  double yaw_err = kNaN, speed_err_kmh = kNaN, fx_un = kNaN, mz_un = kNaN, lat_dev = kNaN;
  double fx_un_mean = kNaN, mz_un_mean = kNaN, speed_err_mean_kmh = kNaN;
};

}  // namespace

double percentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) {
    return kNaN;
  }
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(q * static_cast<double>(v.size()));
  const std::size_t i = rank <= 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  return v[std::min(i, v.size() - 1)];
}

nlohmann::json make_report(const std::string& dir, const ReportOptions& ro) {
  const nlohmann::json campaign = read_json(dir + "/campaign.json");
  const nlohmann::json chaos = read_json(dir + "/chaos.json");
  std::vector<nlohmann::json> events;
  std::size_t bad_lines = 0;
  {
    std::ifstream f(dir + "/faults.jsonl");
    if (!f) {
      throw std::runtime_error(dir + "/faults.jsonl: missing");
    }
    for (std::string line; std::getline(f, line);) {
      auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.is_object()) {
        ++bad_lines;
      } else {
        events.push_back(std::move(j));
      }
    }
  }
  const std::string run_dir = !ro.run_dir.empty()            ? ro.run_dir
                              : chaos["run_dir"].is_string() ? chaos["run_dir"].get<std::string>()
                                                             : dir + "/run";
  nlohmann::json summary;
  const bool have_summary = fs::exists(run_dir + "/summary.json");
  if (have_summary) {
    summary = read_json(run_dir + "/summary.json");
  }
  const Trace tr = read_trace(run_dir + "/trace.csv");
  const double dt = chaos.value("dt_s", 1e-3);

  // The path (lateral deviation), from the scenario.
  std::optional<LanePath> path;
  try {
    svc::ServiceOptions so;
    so.scenario = campaign["system"]["scenario"].get<std::string>();
    so.strategy = campaign["system"]["strategy"].get<std::string>();
    const SimConfig cfg = svc::make_sim_config(so);
    path = cfg.maneuver.path;
  } catch (const std::exception&) {
    path.reset();
  }

  int64_t epoch = 0;
  for (const auto& e : events) {
    if (e.value("event", "") == "run_start") {
      epoch = e["epoch_mono_ns"].get<int64_t>();
    }
  }
  auto run_s_of = [&](int64_t mono) { return static_cast<double>(mono - epoch) * 1e-9; };

  // The trace, by time: peaks over a window.
  const auto* t = tr.col("t_s");
  const auto* r = tr.col("yaw_rate_rad_s");
  const auto* rr = tr.col("yaw_rate_ref_rad_s");
  const auto* vx = tr.col("vx_m_s");
  const auto* vr = tr.col("vx_ref_m_s");
  const auto* fxu = tr.col("fx_unallocated_n");
  const auto* mzu = tr.col("mz_unallocated_nm");
  const auto* x = tr.col("x_m");
  const auto* y = tr.col("y_m");
  const bool trace_ok = t != nullptr && r != nullptr && rr != nullptr && vx != nullptr && vr != nullptr &&
                        fxu != nullptr && mzu != nullptr && x != nullptr && y != nullptr && !t->empty();
  auto peaks = [&](double t0, double t1) {
    Peaks p;
    if (!trace_ok) {
      return p;
    }
    const auto lo = static_cast<std::size_t>(std::lower_bound(t->begin(), t->end(), t0) - t->begin());
    double n = 0, sf = 0, sm = 0, sv = 0;
    for (std::size_t i = lo; i < t->size() && (*t)[i] < t1; ++i) {
      auto mx = [](double& a, double b) { a = std::isfinite(a) ? std::max(a, b) : b; };
      mx(p.yaw_err, std::abs((*r)[i] - (*rr)[i]));
      mx(p.speed_err_kmh, std::abs((*vr)[i] - (*vx)[i]) * 3.6);
      mx(p.fx_un, std::abs((*fxu)[i]));
      mx(p.mz_un, std::abs((*mzu)[i]));
      if (path) {
        mx(p.lat_dev, std::abs((*y)[i] - path->y_m((*x)[i])));
      }
      sf += std::abs((*fxu)[i]);
      sm += std::abs((*mzu)[i]);
      sv += std::abs((*vr)[i] - (*vx)[i]) * 3.6;
      n += 1;
    }
    if (n > 0) {
      p.fx_un_mean = sf / n;
      p.mz_un_mean = sm / n;
      p.speed_err_mean_kmh = sv / n;
    }
    return p;
  };

  // Liveliness losses, as the allocator saw them (its own stamps).
  std::map<std::string, std::vector<int64_t>> losses;
  if (have_summary && summary.contains("realtime") && summary["realtime"].contains("allocator_wheels")) {
    for (const auto& [w, v] : summary["realtime"]["allocator_wheels"]["wheels"].items()) {
      for (const auto& l : v.value("loss_events", nlohmann::json::array())) {
        losses["wheel-" + w].push_back(l["stamp_ns"].get<int64_t>());
      }
    }
  }
  auto first_after = [&](const std::string& ev, const std::string& target, int64_t from, int64_t to) -> int64_t {
    for (const auto& e : events) {
      if (e.value("event", "") == ev && e.value("target", "") == target) {
        const int64_t m = e["mono_ns"].get<int64_t>();
        if (m >= from && m < to) {
          return m;
        }
      }
    }
    return 0;
  };

  std::vector<const nlohmann::json*> injects;
  for (const auto& e : events) {
    if (e.value("event", "") == "inject") {
      injects.push_back(&e);
    }
  }
  // A stop of another service (allocator, plant, motion, recorder): did the service see its own stall (summary.json
  // realtime.own_stalls), did the wheels reach their safe state within the command timeout, how long after SIGCONT
  // was every wheel allocated and commanded again, and was any healthy wheel left out of the allocation because of
  // the other's stall (an exclusion from the stop to kStopJudgedMs after SIGCONT; a wheel struck by a fault of its
  // own in that window is not counted, nor waited for).
  const double timeout_ms = kCommandTimeoutPeriods * dt * 1e3;
  auto judge_stop = [&](nlohmann::json& f, const nlohmann::json& e, int64_t t0, int64_t search_end) {
    int64_t resume = 0;
    for (const auto& x2 : events) {
      if (x2.value("event", "") == "resume" && x2.value("index", -1) == e["index"].get<int>()) {
        resume = x2["mono_ns"].get<int64_t>();
      }
    }
    f["resumed"] = resume > 0;
    // the stopped service's own view: a stall of its own overlapping the stop
    double own_ms = kNaN;
    const std::string service = e["target"].get<std::string>();
    if (have_summary && summary.contains("realtime") && summary["realtime"].contains("own_stalls") &&
        summary["realtime"]["own_stalls"].contains(service)) {
      for (const auto& st : summary["realtime"]["own_stalls"][service]["stalls"]) {
        const int64_t a = st["start_stamp_ns"].get<int64_t>();
        const int64_t b = st["end_stamp_ns"].get<int64_t>();
        // the longest stall overlapping the stop (a loaded machine adds short ones beside it)
        if (a <= (resume > 0 ? resume : t0) && b >= t0 &&
            (!std::isfinite(own_ms) || st["gap_ms"].get<double>() > own_ms)) {
          own_ms = st["gap_ms"].get<double>();
          f["own_stall_steps"] = {st["step_before"], st["step_resumed"]};
        }
      }
    }
    f["own_stall_ms"] = num(own_ms);
    bool hang_reported = false;
    if (have_summary && summary.contains("launcher") && summary["launcher"].contains("hangs")) {
      for (const auto& h : summary["launcher"]["hangs"]) {
        hang_reported = hang_reported || h.value("service", "").find(service) != std::string::npos;
      }
    }
    f["hang_reported"] = hang_reported;
    f["detected"] = std::isfinite(own_ms) || hang_reported || f["run_fault"].is_string();
    // the wheels' safe state: from the allocator's last status before it to the wheel's first stale state
    int safe = 0;
    double safe_worst = kNaN;
    for (std::size_t w = 0; w < 4; ++w) {
      const std::string wt = "wheel-" + std::string(kWheelNames[w]);
      const int64_t m = first_after("wheel_safe_state", wt, t0, resume > 0 ? resume : search_end);
      for (const auto& x2 : events) {
        if (x2.value("event", "") == "wheel_safe_state" && x2.value("target", "") == wt &&
            x2["mono_ns"].get<int64_t>() == m && m > 0 && x2["last_allocator_status_stamp_ns"].is_number()) {
          const double d = ms(m, x2["last_allocator_status_stamp_ns"].get<int64_t>());
          safe_worst = std::isfinite(safe_worst) ? std::max(safe_worst, d) : d;
          ++safe;
          break;
        }
      }
    }
    f["wheels_in_safe_state"] = safe;
    f["safe_state_after_last_command_ms"] = num(safe_worst);
    f["command_timeout_ms"] = timeout_ms;
    if (resume == 0) {
      return;
    }
    // healthy wheels left out because of the other's stall, and the time to full allocation after SIGCONT: every
    // wheel allocated (AllocatorStatus) and, if it went to its safe state, commanded again (its WheelState)
    const int64_t judged_end = resume + static_cast<int64_t>(kStopJudgedMs * 1e6);
    int excluded = 0;  // wheels
    int episodes = 0;  // exclusions (a wheel may leave and come back more than once)
    int64_t back = resume;
    bool all_back = true;
    for (std::size_t w = 0; w < 4; ++w) {
      const std::string wt = "wheel-" + std::string(kWheelNames[w]);
      bool struck = false;  // a wheel that a fault of its own strikes in the window is not a healthy one
      for (const nlohmann::json* q : injects) {
        const int64_t m = (*q)["mono_ns"].get<int64_t>();
        struck = struck || ((*q)["target"] == wt && m >= t0 && m < judged_end);
      }
      if (struck) {
        continue;
      }
      bool out = false;
      bool wheel_out = false;
      int64_t last_in = 0;
      for (const auto& x2 : events) {
        const std::string ev = x2.value("event", "");
        const int64_t m = x2["mono_ns"].get<int64_t>();
        if (x2.value("target", "") != wt || m < t0 || m >= search_end) {
          continue;
        }
        if (ev == "excluded" && m < judged_end) {
          episodes += out ? 0 : 1;
          wheel_out = true;
          out = true;
        } else if (ev == "readmitted" && out) {
          out = false;
          last_in = std::max(last_in, m);
        }
      }
      const int64_t safe_at = first_after("wheel_safe_state", wt, t0, judged_end);
      const int64_t commanded = safe_at > 0 ? first_after("wheel_commanded", wt, safe_at, search_end) : 0;
      if (out || (safe_at > 0 && commanded == 0)) {
        all_back = false;
      }
      back = std::max({back, last_in, commanded});
      excluded += wheel_out ? 1 : 0;
    }
    f["healthy_wheels_excluded"] = excluded;
    f["healthy_wheel_exclusions"] = episodes;
    f["full_allocation_after_resume_ms"] = num(all_back ? ms(back, resume) : kNaN);
  };

  const double run_end_s = trace_ok ? t->back() + dt : 1e9;
  nlohmann::json per = nlohmann::json::array();
  std::map<std::string, std::vector<double>> dist;
  int expected_detect = 0, detected = 0, restarts = 0, rejoined = 0;
  int other_stops = 0, healthy_excluded = 0, other_stops_back = 0;
  for (std::size_t k = 0; k < injects.size(); ++k) {
    const nlohmann::json& e = *injects[k];
    const std::string kind = e["fault"].get<std::string>();
    const std::string target = e["target"].get<std::string>();
    const int64_t t0 = e["mono_ns"].get<int64_t>();
    const int64_t next = k + 1 < injects.size() ? (*injects[k + 1])["mono_ns"].get<int64_t>() : INT64_MAX;
    const int64_t wend = std::min(next, t0 + static_cast<int64_t>(ro.window_s * 1e9));
    // A fault's own detection is looked for until the next fault on the same target (at most 2 s): a later
    // exclusion is another fault's, or the machine's.
    int64_t next_same = INT64_MAX;
    for (std::size_t q = k + 1; q < injects.size(); ++q) {
      if ((*injects[q])["target"] == target) {
        next_same = (*injects[q])["mono_ns"].get<int64_t>();
        break;
      }
    }
    const int64_t search_end = std::min(next_same, t0 + 2'000'000'000);
    const bool wheel = wheel_index(target) >= 0;
    nlohmann::json f = {{"index", e["index"]}, {"fault", kind},       {"target", target},
                        {"pid", e["pid"]},     {"run_s", e["run_s"]}, {"step", e["step"]}};
    double excl = kNaN, live = kNaN, rep = kNaN, rejoin = kNaN, zero_ms = kNaN;
    if (wheel) {
      const bool self = kind == "torque-lost" || kind == "torque-stuck" || kind == "derate";
      // Was the wheel in the allocation when the fault came? (On a stalled machine it may already be out.)
      bool out_already = false;
      for (const auto& x2 : events) {
        const std::string ev = x2.value("event", "");
        if ((ev == "excluded" || ev == "readmitted") && x2.value("target", "") == target &&
            x2["mono_ns"].get<int64_t>() < t0) {
          out_already = ev == "excluded";
        }
      }
      f["already_excluded"] = out_already;
      // A derated wheel stays in the allocation (its limits cut); a self-reported fault keeps its process alive.
      if (kind != "derate") {
        const int64_t m = first_after("excluded", target, t0, search_end);
        excl = m > 0 ? ms(m, t0) : kNaN;
      }
      if (!self) {
        for (const int64_t l : losses[target]) {
          if (l >= t0 && l < search_end) {
            live = ms(l, t0);
            break;
          }
        }
      } else {
        const int64_t q = first_after("wheel_reported", target, t0, search_end);
        rep = q > 0 ? ms(q, t0) : kNaN;
      }
      ++expected_detect;
      const bool ok = kind == "derate" ? std::isfinite(rep) : (std::isfinite(excl) || out_already);
      detected += ok ? 1 : 0;
      f["detected"] = ok;
      if (kind == "restart" || kind == "stop") {
        ++restarts;
        int64_t from = t0;
        for (const auto& x2 : events) {
          const std::string ev = x2.value("event", "");
          if ((ev == "restart" || ev == "resume") && x2.value("index", -1) == e["index"].get<int>()) {
            from = x2["mono_ns"].get<int64_t>();
          }
        }
        const int64_t back = first_after("readmitted", target, from, from + 5'000'000'000);
        rejoin = back > 0 ? ms(back, from) : kNaN;
        rejoined += std::isfinite(rejoin) ? 1 : 0;
        f["rejoined"] = std::isfinite(rejoin);
      }
    } else {
      // Another service: the wheels must go to zero torque by themselves (their command timeout), the launcher
      // must end the run with a reason.
      double worst = kNaN;
      int zeroed = 0;
      for (std::size_t w = 0; w < 4; ++w) {
        const std::string wt = "wheel-" + std::string(kWheelNames[w]);
        for (const auto& x2 : events) {
          if (x2.value("event", "") == "wheel_safe_state" && x2.value("target", "") == wt &&
              x2["mono_ns"].get<int64_t>() >= t0 && x2["last_allocator_status_stamp_ns"].is_number()) {
            const int64_t last_cmd = x2["last_allocator_status_stamp_ns"].get<int64_t>();
            const int64_t z =
                first_after("wheel_zero_torque", wt, x2["mono_ns"].get<int64_t>() - 1, search_end + 8'000'000'000);
            if (z > 0) {
              worst = std::isfinite(worst) ? std::max(worst, ms(z, last_cmd)) : ms(z, last_cmd);
              ++zeroed;
            }
            break;
          }
        }
      }
      zero_ms = worst;
      f["wheels_at_zero_torque"] = zeroed;
      f["run_fault"] = have_summary && summary.contains("launcher") ? summary["launcher"]["run_fault"] : nullptr;
      if (kind == "stop") {
        judge_stop(f, e, t0, search_end);
      }
    }
    const Peaks p = peaks(run_s_of(t0), std::min(run_s_of(wend), run_end_s));
    f["exclusion_ms"] = num(excl);
    f["liveliness_loss_ms"] = num(live);
    f["reported_ms"] = num(rep);
    f["rejoin_ms"] = num(rejoin);
    f["zero_torque_after_last_command_ms"] = num(zero_ms);
    // Wheel faults: detected when the allocator leaves the wheel out, reacted to by the next command without it.
    // Other services: the wheels detect the silence (their command timeout) and react by ramping to zero torque.
    // A derated wheel: reported, and its limits cut from the next allocation on.
    const double det_react = std::isfinite(excl)                        ? excl + dt * 1e3
                             : (kind == "derate" && std::isfinite(rep)) ? rep + dt * 1e3
                                                                        : zero_ms;
    f["detection_reaction_ms"] = num(det_react);
    f["ftti_margin_ms"] = num(std::isfinite(det_react) ? kFttiMs - det_react : kNaN);
    f["peak_yaw_rate_error_rad_s"] = num(p.yaw_err);
    f["peak_lateral_deviation_m"] = num(p.lat_dev);
    f["peak_speed_error_kmh"] = num(p.speed_err_kmh);
    f["mean_speed_error_kmh"] = num(p.speed_err_mean_kmh);
    f["peak_fx_unallocated_n"] = num(p.fx_un);
    f["mean_fx_unallocated_n"] = num(p.fx_un_mean);
    f["peak_mz_unallocated_nm"] = num(p.mz_un);
    f["mean_mz_unallocated_nm"] = num(p.mz_un_mean);
    f["window_s"] = std::min(run_s_of(wend), run_end_s) - run_s_of(t0);
    if (f.contains("healthy_wheels_excluded")) {
      ++other_stops;
      healthy_excluded += f["healthy_wheels_excluded"].get<int>();
      other_stops_back += f["full_allocation_after_resume_ms"].is_number() ? 1 : 0;
    }
    for (const char* key : {"exclusion_ms", "liveliness_loss_ms", "reported_ms", "rejoin_ms", "detection_reaction_ms",
                            "peak_yaw_rate_error_rad_s", "peak_lateral_deviation_m", "peak_speed_error_kmh",
                            "peak_fx_unallocated_n", "peak_mz_unallocated_nm", "zero_torque_after_last_command_ms",
                            "full_allocation_after_resume_ms", "own_stall_ms", "safe_state_after_last_command_ms"}) {
      if (f.contains(key) && f[key].is_number()) {
        dist[key].push_back(f[key].get<double>());
      }
    }
    per.push_back(f);
  }
  // Before the first fault: the same peaks with every wheel (a reference).
  nlohmann::json baseline = nullptr;
  if (!injects.empty()) {
    const double t1 = run_s_of((*injects.front())["mono_ns"].get<int64_t>());
    if (t1 > 0.7) {
      const Peaks p = peaks(0.5, t1);
      baseline = {{"from_s", 0.5},
                  {"to_s", t1},
                  {"peak_yaw_rate_error_rad_s", num(p.yaw_err)},
                  {"peak_lateral_deviation_m", num(p.lat_dev)},
                  {"peak_speed_error_kmh", num(p.speed_err_kmh)},
                  {"peak_fx_unallocated_n", num(p.fx_un)},
                  {"peak_mz_unallocated_nm", num(p.mz_un)}};
    }
  }
  nlohmann::json distj = nlohmann::json::object();
  for (const auto& [k, v] : dist) {
    distj[k] = {{"n", v.size()},
                {"p50", num(percentile(v, 0.5))},
                {"p99", num(percentile(v, 0.99))},
                {"max", num(percentile(v, 1.0))}};
  }
  long rss_growth_max = 0, fd_growth_max = 0;
  std::string rss_worst;
  for (const auto& p : chaos["processes"]) {
    if (p["growth_observed_s"].get<double>() < 1.0) {
      continue;  // too short-lived to speak of growth
    }
    const long g = p["rss_growth_kb"].get<long>();
    if (g > rss_growth_max) {
      rss_growth_max = g;
      rss_worst = p["service"].get<std::string>() + " pid " + std::to_string(p["pid"].get<long>());
    }
    fd_growth_max = std::max(fd_growth_max, p["fd_growth"].get<long>());
  }
  const bool record_complete =
      have_summary && summary.contains("recorder") && summary["recorder"].value("complete", false);
  // Every step recorded, in order (steps recorded without a killed wheel are the experiment, not a gap).
  const bool steps_recorded =
      have_summary && summary.contains("recorder") &&
      summary["recorder"].value("steps_recorded", 0ULL) == summary["recorder"].value("steps_expected", 1ULL) &&
      summary["recorder"].value("samples_out_of_order", 1ULL) == 0;
  nlohmann::json rep = {
      {"campaign", campaign["name"]},
      {"scenario", campaign["system"]["scenario"]},
      {"strategy", campaign["system"]["strategy"]},
      {"random_seed", campaign.value("random_seed", nlohmann::json(nullptr))},
      {"faults_planned", campaign["faults"].size()},
      {"faults_injected", injects.size()},
      {"faults", per},
      {"baseline_before_faults", baseline},
      {"distributions", distj},
      {"wheel_faults", expected_detect},
      {"wheel_faults_detected", detected},
      {"restarts_and_stops", restarts},
      {"rejoined", rejoined},
      {"stops_of_other_services", other_stops},
      {"stops_of_other_services_back_in_full_allocation", other_stops_back},
      {"healthy_wheels_excluded_by_other_stops", healthy_excluded},
      {"leftover_processes", chaos["leftover_processes"].size()},
      {"crashes", chaos["crashes"].size()},
      {"launcher_exit", chaos["launcher_exit"]},
      {"run_fault", have_summary && summary.contains("launcher") ? summary["launcher"]["run_fault"] : nullptr},
      {"summary_present", have_summary},
      {"record_complete", record_complete},
      {"trace_rows", tr.rows},
      {"trace_bad_rows", tr.bad_rows},
      {"fault_log_bad_lines", bad_lines},
      {"every_step_recorded", steps_recorded},
      {"incomplete_records",
       (have_summary ? 0 : 1) + (steps_recorded ? 0 : 1) + (tr.bad_rows > 0 ? 1 : 0) + (bad_lines > 0 ? 1 : 0)},
      {"load_average", chaos.value("load_average", nlohmann::json(nullptr))},
      {"rss_growth_kb_max", rss_growth_max},
      {"rss_growth_worst", rss_worst},
      {"fd_growth_max", fd_growth_max},
      {"ftti_ms", kFttiMs}};

  // Plots (gnuplot, as tools/results): the trace with the faults marked, and the latencies per fault.
  std::string plot_note;
  if (ro.plots && trace_ok) {
    const std::string data = dir + "/report-trace.dat";
    {
      std::ofstream d(data);
      const std::size_t stride = std::max<std::size_t>(1, t->size() / 20000);
      const auto* wa = tr.col("wheels_allocated");
      for (std::size_t i = 0; i < t->size(); i += stride) {
        const double lat = path ? (*y)[i] - path->y_m((*x)[i]) : 0.0;
        const auto mask = wa != nullptr ? static_cast<unsigned>((*wa)[i]) : 15U;
        d << (*t)[i] << ' ' << (*r)[i] - (*rr)[i] << ' ' << ((*vr)[i] - (*vx)[i]) * 3.6 << ' ' << (*fxu)[i] << ' '
          << (*mzu)[i] << ' ' << lat << ' ' << __builtin_popcount(mask & 15U) << '\n';
      }
    }
    {
      std::ofstream d(dir + "/report-latency.dat");
      for (const auto& f : per) {
        d << f["index"].get<int>() << ' ' << (f["exclusion_ms"].is_number() ? f["exclusion_ms"].get<double>() : kNaN)
          << ' ' << (f["liveliness_loss_ms"].is_number() ? f["liveliness_loss_ms"].get<double>() : kNaN) << ' '
          << (f["rejoin_ms"].is_number() ? f["rejoin_ms"].get<double>() : kNaN) << '\n';
      }
    }
    std::ofstream gp(dir + "/report.gp");
    gp << "set terminal pngcairo size 1200,1000 font ',10'\nset output '" << dir << "/report-trace.png'\n";
    gp << "set lmargin 12\nset multiplot layout 5,1 title 'Campaign " << campaign["name"].get<std::string>() << " ("
       << campaign["system"]["scenario"].get<std::string>() << ", " << campaign["system"]["strategy"].get<std::string>()
       << "): faults marked'\nset grid\nunset key\n";
    for (const auto& f : per) {
      gp << "set arrow from " << f["run_s"].get<double>() << ", graph 0 to " << f["run_s"].get<double>()
         << ", graph 1 nohead lc rgb '#cc0000' dt 2\n";
    }
    gp << "set ylabel 'yaw-rate err rad/s'\nplot '" << data << "' u 1:2 w l lc rgb '#1f77b4'\n";
    gp << "set ylabel 'speed err km/h'\nplot '" << data << "' u 1:3 w l lc rgb '#2ca02c'\n";
    gp << "set ylabel 'unalloc. Fx N'\nplot '" << data << "' u 1:4 w l lc rgb '#ff7f0e'\n";
    gp << "set ylabel 'unalloc. Mz N m'\nplot '" << data << "' u 1:5 w l lc rgb '#9467bd'\n";
    gp << "set ylabel 'wheels allocated'\nset xlabel 'run time s'\nset yrange [0:4.5]\nplot '" << data
       << "' u 1:7 w steps lc rgb '#000000'\nunset multiplot\n";
    gp << "reset\nset terminal pngcairo size 900,500 font ',10'\nset output '" << dir << "/report-latency.png'\n";
    gp << "set grid\nset key top left\nset xlabel 'fault'\nset ylabel 'ms'\nset logscale y\n";
    gp << "plot '" << dir
       << "/report-latency.dat' u 1:2 w p pt 7 t 'fault -> excluded from the allocation', '' u 1:3 w p pt 5 t "
          "'fault -> liveliness lost', '' u 1:4 w p pt 9 t 'restart/resume -> taken back'\n";
    gp.close();
    const std::string cmd = "gnuplot '" + dir + "/report.gp' 2>'" + dir + "/report-gnuplot.log'";
    if (std::system(cmd.c_str()) != 0) {
      plot_note = "gnuplot failed or is missing (see report-gnuplot.log): no plots";
    }
  } else if (ro.plots) {
    plot_note = "no trace: no plots";
  }
  rep["plots"] =
      plot_note.empty() ? nlohmann::json::array({"report-trace.png", "report-latency.png"}) : nlohmann::json::array();
  write_json_file(dir + "/report.json", rep);

  // The markdown.
  std::ofstream md(dir + "/report.md");
  md << "# Fault campaign `" << campaign["name"].get<std::string>() << "`\n\n";
  md << "Generated by `ev4wd-chaos report` from this directory's records (faults.jsonl, chaos.json, run/summary.json, "
        "run/trace.csv). System: "
     << campaign["system"]["scenario"].get<std::string>() << ", strategy "
     << campaign["system"]["strategy"].get<std::string>() << ", real time.";
  if (rep["random_seed"].is_number()) {
    md << " Random campaign, seed " << rep["random_seed"] << ".";
  }
  md << "\n\n## Verdict\n\n";
  md << "| check | value |\n| --- | --- |\n";
  md << "| faults injected / planned | " << injects.size() << " / " << campaign["faults"].size() << " |\n";
  md << "| wheel faults detected | " << detected << " / " << expected_detect << " |\n";
  md << "| restarts and hangs taken back | " << rejoined << " / " << restarts << " |\n";
  if (other_stops > 0) {
    md << "| stops of other services: back in full allocation / stops | " << other_stops_back << " / " << other_stops
       << " |\n";
    md << "| healthy wheels excluded because of another service's stop (must be 0) | " << healthy_excluded << " |\n";
  }
  md << "| processes left running | " << chaos["leftover_processes"].size() << " |\n";
  md << "| crashes (exits nobody caused) | " << chaos["crashes"].size() << " |\n";
  md << "| incomplete records | " << rep["incomplete_records"] << " (summary " << (have_summary ? "present" : "MISSING")
     << ", every step recorded in order: " << (steps_recorded ? "yes" : "NO") << ", recorder "
     << (record_complete ? "complete" : "not complete (e.g. steps recorded without a lost wheel)") << ", "
     << tr.bad_rows << " bad trace rows, " << bad_lines << " bad log lines) |\n";
  md << "| run ended by | " << (rep["run_fault"].is_string() ? rep["run_fault"].get<std::string>() : "its end")
     << " |\n";
  md << "| largest RSS growth of a process | " << rss_growth_max << " kB"
     << (rss_worst.empty() ? "" : " (" + rss_worst + ")") << " |\n";
  md << "| largest descriptor growth of a process | " << fd_growth_max << " |\n";
  if (rep["load_average"].is_object()) {
    md << "| machine load (1 min average) at start / end | " << rep["load_average"]["start"] << " / "
       << rep["load_average"]["end"] << " |\n";
  }
  md << "\n";
  md << "## Per fault\n\nLatencies from the moment the fault was sent (CLOCK_MONOTONIC, same host): to the allocator "
        "leaving the wheel out (its AllocatorStatus), to its liveliness loss (the allocator's WriterMonitor), to the "
        "wheel's own report (WheelState health); rejoin: from the new process (restart) or SIGCONT (stop) to the "
        "allocator taking the wheel back. Detection + reaction = exclusion + one control period (the next command "
        "is computed without the wheel); FTTI "
     << kFttiMs
     << " ms. Peaks over the fault's window (until the next "
        "fault, at most "
     << ro.window_s << " s).\n\n";
  md << "| # | fault | target | t s | excluded ms | liveliness ms | reported ms | det.+react. ms | FTTI margin ms | "
        "rejoin ms "
        "| peak yaw-rate err rad/s | peak lat. dev. m | peak speed err km/h | peak Fx unalloc. N | peak Mz unalloc. N "
        "m |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  auto g = [](const nlohmann::json& f, const char* k, int prec) {
    return f[k].is_number() ? fmt_num(f[k].get<double>(), prec) : std::string("-");
  };
  for (const auto& f : per) {
    md << "| " << f["index"] << " | " << f["fault"].get<std::string>() << " | " << f["target"].get<std::string>()
       << " | " << fmt_num(f["run_s"].get<double>(), 3) << " | " << g(f, "exclusion_ms", 1) << " | "
       << g(f, "liveliness_loss_ms", 1) << " | " << g(f, "reported_ms", 1) << " | " << g(f, "detection_reaction_ms", 1)
       << " | " << g(f, "ftti_margin_ms", 1) << " | " << g(f, "rejoin_ms", 0) << " | "
       << g(f, "peak_yaw_rate_error_rad_s", 4) << " | " << g(f, "peak_lateral_deviation_m", 3) << " | "
       << g(f, "peak_speed_error_kmh", 2) << " | " << g(f, "peak_fx_unallocated_n", 0) << " | "
       << g(f, "peak_mz_unallocated_nm", 0) << " |\n";
    if (f.contains("wheels_at_zero_torque")) {
      md << "|  | (" << f["wheels_at_zero_torque"] << " wheels at zero torque "
         << g(f, "zero_torque_after_last_command_ms", 1)
         << " ms after the allocator's last command) | | | | | | | | | | | | | |\n";
    }
  }
  if (other_stops > 0) {
    md << "\n## Stops of other services\n\nA stop (SIGSTOP, then SIGCONT) of the allocator, the plant, motion or the "
          "recorder: the stall the stopped service measured itself (summary.json `realtime.own_stalls`, its steps), "
          "whether the launcher reported it hung, the wheels in their safe state and how long after the allocator's "
          "last command (the command timeout is "
       << fmt_num(timeout_ms, 0)
       << " ms, plus the wheel's tick), the healthy wheels left out of the allocation from the stop to "
       << fmt_num(kStopJudgedMs, 0)
       << " ms after SIGCONT (must be 0), and the time from SIGCONT until every wheel was allocated and, if it had "
          "gone to its safe state, commanded again (its WheelState).\n\n";
    md << "| # | target | t s | own stall ms (steps) | hang reported | wheels in safe state | safe state after last "
          "command ms | healthy wheels excluded | full allocation after SIGCONT ms |\n";
    md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& f : per) {
      if (!f.contains("healthy_wheels_excluded")) {
        continue;
      }
      std::string steps;
      if (f.contains("own_stall_steps")) {
        steps = " (" + std::to_string(f["own_stall_steps"][0].get<std::uint64_t>()) + " - " +
                std::to_string(f["own_stall_steps"][1].get<std::uint64_t>()) + ")";
      }
      md << "| " << f["index"] << " | " << f["target"].get<std::string>() << " | "
         << fmt_num(f["run_s"].get<double>(), 3) << " | " << g(f, "own_stall_ms", 1) << steps << " | "
         << (f["hang_reported"].get<bool>() ? "yes" : "no") << " | " << f["wheels_in_safe_state"] << " | "
         << g(f, "safe_state_after_last_command_ms", 1) << " | " << f["healthy_wheels_excluded"] << " | "
         << g(f, "full_allocation_after_resume_ms", 1) << " |\n";
    }
  }
  if (baseline.is_object()) {
    md << "\nBefore the first fault (" << fmt_num(baseline["from_s"].get<double>(), 1) << " - "
       << fmt_num(baseline["to_s"].get<double>(), 2) << " s, every wheel): peak yaw-rate error "
       << (baseline["peak_yaw_rate_error_rad_s"].is_number()
               ? fmt_num(baseline["peak_yaw_rate_error_rad_s"].get<double>(), 4)
               : "-")
       << " rad/s, lateral deviation "
       << (baseline["peak_lateral_deviation_m"].is_number()
               ? fmt_num(baseline["peak_lateral_deviation_m"].get<double>(), 3)
               : "-")
       << " m, speed error "
       << (baseline["peak_speed_error_kmh"].is_number() ? fmt_num(baseline["peak_speed_error_kmh"].get<double>(), 2)
                                                        : "-")
       << " km/h.\n";
  }
  md << "\n## Over the campaign\n\n| quantity | n | p50 | p99 | max |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& [k, v] : distj.items()) {
    md << "| " << k << " | " << v["n"] << " | " << (v["p50"].is_number() ? fmt_num(v["p50"].get<double>(), 4) : "-")
       << " | " << (v["p99"].is_number() ? fmt_num(v["p99"].get<double>(), 4) : "-") << " | "
       << (v["max"].is_number() ? fmt_num(v["max"].get<double>(), 4) : "-") << " |\n";
  }
  md << "\n## Processes (RSS and descriptors from /proc, sampled while they ran)\n\n";
  md << "Growth: from a sample once the process had run 2 s (and the run 5 s) to its last sample.\n\n";
  md << "| service | pid | started by chaos | observed s | RSS first kB | RSS at base kB | RSS last kB | growth kB | "
        "fds first | fds last | fd growth | exit |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : chaos["processes"]) {
    md << "| " << p["service"].get<std::string>() << " | " << p["pid"] << " | "
       << (p["started_by_chaos"].get<bool>() ? "yes" : "no") << " | " << fmt_num(p["observed_s"].get<double>(), 1)
       << " | " << p["rss_kb_first"] << " | " << p["rss_kb_base"] << " | " << p["rss_kb_last"] << " | "
       << p["rss_growth_kb"] << " | " << p["fd_first"] << " | " << p["fd_last"] << " | " << p["fd_growth"] << " | "
       << (p.contains("exit") ? p["exit"].get<std::string>() : "-") << " |\n";
  }
  if (!plot_note.empty()) {
    md << "\n" << plot_note << "\n";
  } else if (ro.plots) {
    md << "\n![trace](report-trace.png)\n\n![latencies](report-latency.png)\n";
  }
  return rep;
}

}  // namespace ev4wd::chaos

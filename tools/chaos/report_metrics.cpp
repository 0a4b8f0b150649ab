#include "report_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "campaign.hpp"
#include "core/types.hpp"

namespace ev4wd::chaos {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double ms(std::int64_t a, std::int64_t b) {
  return static_cast<double>(a - b) * 1e-6;
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string wheel_target(std::size_t w) {
  return "wheel-" + std::string(kWheelNames[w]);
}

/// A wheel's fault: the allocator leaving it out (exclusion_ms; a derated wheel stays in), its liveliness loss or,
/// for a fault the drive reports itself, that report (reported_ms); a restart or stop: how long until it was taken
/// back (rejoin_ms). Sets excl, live, rep, rejoin.
void judge_wheel(nlohmann::json& f, const FaultEvents& events,
                 const std::map<std::string, std::vector<std::int64_t>>& losses, const nlohmann::json& e,
                 std::int64_t t0, std::int64_t search_end, double& excl, double& live, double& rep, double& rejoin) {
  const std::string kind = e["fault"].get<std::string>();
  const std::string target = e["target"].get<std::string>();
  const bool self = kind == "torque-lost" || kind == "torque-stuck" || kind == "derate";
  // Was the wheel in the allocation when the fault came? (On a stalled machine it may already be out.)
  bool out_already = false;
  for (const auto& x2 : events.all()) {
    const std::string ev = x2.value("event", "");
    if ((ev == "excluded" || ev == "readmitted") && x2.value("target", "") == target &&
        x2["mono_ns"].get<std::int64_t>() < t0) {
      out_already = ev == "excluded";
    }
  }
  f["already_excluded"] = out_already;
  // A derated wheel stays in the allocation (its limits cut); a self-reported fault keeps its process alive.
  if (kind != "derate") {
    const std::int64_t m = events.first_after("excluded", target, t0, search_end);
    excl = m > 0 ? ms(m, t0) : kNaN;
  }
  if (!self) {
    const auto it = losses.find(target);
    if (it != losses.end()) {
      for (const std::int64_t l : it->second) {
        if (l >= t0 && l < search_end) {
          live = ms(l, t0);
          break;
        }
      }
    }
  } else {
    const std::int64_t q = events.first_after("wheel_reported", target, t0, search_end);
    rep = q > 0 ? ms(q, t0) : kNaN;
  }
  const bool ok = kind == "derate" ? std::isfinite(rep) : (std::isfinite(excl) || out_already);
  f["detected"] = ok;
  if (kind == "restart" || kind == "stop") {
    std::int64_t from = t0;
    for (const auto& x2 : events.all()) {
      const std::string ev = x2.value("event", "");
      if ((ev == "restart" || ev == "resume") && x2.value("index", -1) == e["index"].get<int>()) {
        from = x2["mono_ns"].get<std::int64_t>();
      }
    }
    const std::int64_t back = events.first_after("readmitted", target, from, from + 5'000'000'000);
    rejoin = back > 0 ? ms(back, from) : kNaN;
    f["rejoined"] = std::isfinite(rejoin);
  }
}

/// Another service's fault: the wheels must go to zero torque by themselves (their command timeout), the launcher
/// must end the run with a reason. Returns the worst time from the allocator's last command to zero torque.
double judge_other_service(nlohmann::json& f, const CampaignRecords& records, const FaultEvents& events,
                           std::int64_t t0, std::int64_t search_end) {
  double worst = kNaN;
  int zeroed = 0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::string wt = wheel_target(w);
    for (const auto& x2 : events.all()) {
      if (x2.value("event", "") == "wheel_safe_state" && x2.value("target", "") == wt &&
          x2["mono_ns"].get<std::int64_t>() >= t0 && x2["last_allocator_status_stamp_ns"].is_number()) {
        const std::int64_t last_cmd = x2["last_allocator_status_stamp_ns"].get<std::int64_t>();
        const std::int64_t z = events.first_after("wheel_zero_torque", wt, x2["mono_ns"].get<std::int64_t>() - 1,
                                                  search_end + 8'000'000'000);
        if (z > 0) {
          worst = std::isfinite(worst) ? std::max(worst, ms(z, last_cmd)) : ms(z, last_cmd);
          ++zeroed;
        }
        break;
      }
    }
  }
  f["wheels_at_zero_torque"] = zeroed;
  f["run_fault"] =
      records.have_summary && records.summary.contains("launcher") ? records.summary["launcher"]["run_fault"] : nullptr;
  return worst;
}

/// A stop of another service (allocator, plant, motion, recorder): did the service see its own stall (summary.json
/// realtime.own_stalls), did the wheels reach their safe state within the command timeout, how long after SIGCONT
/// was every wheel allocated and commanded again, and was any healthy wheel left out of the allocation because of
/// the other's stall (an exclusion from the stop to kStopJudgedMs after SIGCONT; a wheel struck by a fault of its
/// own in that window is not counted, nor waited for).
void judge_stop(nlohmann::json& f, const CampaignRecords& records, const FaultEvents& events, const nlohmann::json& e,
                std::int64_t t0, std::int64_t search_end) {
  const nlohmann::json& summary = records.summary;
  const bool have_summary = records.have_summary;
  std::int64_t resume = 0;
  for (const auto& x2 : events.all()) {
    if (x2.value("event", "") == "resume" && x2.value("index", -1) == e["index"].get<int>()) {
      resume = x2["mono_ns"].get<std::int64_t>();
    }
  }
  f["resumed"] = resume > 0;
  // the stopped service's own view: a stall of its own overlapping the stop
  double own_ms = kNaN;
  const std::string service = e["target"].get<std::string>();
  if (have_summary && summary.contains("realtime") && summary["realtime"].contains("own_stalls") &&
      summary["realtime"]["own_stalls"].contains(service)) {
    for (const auto& st : summary["realtime"]["own_stalls"][service]["stalls"]) {
      const std::int64_t a = st["start_stamp_ns"].get<std::int64_t>();
      const std::int64_t b = st["end_stamp_ns"].get<std::int64_t>();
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
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::string wt = wheel_target(w);
    const std::int64_t m = events.first_after("wheel_safe_state", wt, t0, resume > 0 ? resume : search_end);
    for (const auto& x2 : events.all()) {
      if (x2.value("event", "") == "wheel_safe_state" && x2.value("target", "") == wt &&
          x2["mono_ns"].get<std::int64_t>() == m && m > 0 && x2["last_allocator_status_stamp_ns"].is_number()) {
        const double d = ms(m, x2["last_allocator_status_stamp_ns"].get<std::int64_t>());
        safe_worst = std::isfinite(safe_worst) ? std::max(safe_worst, d) : d;
        ++safe;
        break;
      }
    }
  }
  f["wheels_in_safe_state"] = safe;
  f["safe_state_after_last_command_ms"] = num(safe_worst);
  f["command_timeout_ms"] = command_timeout_ms(records.dt_s);
  if (resume == 0) {
    return;
  }
  // healthy wheels left out because of the other's stall, and the time to full allocation after SIGCONT: every
  // wheel allocated (AllocatorStatus) and, if it went to its safe state, commanded again (its WheelState)
  const std::int64_t judged_end = resume + static_cast<std::int64_t>(kStopJudgedMs * 1e6);
  int excluded = 0;  // wheels
  int episodes = 0;  // exclusions (a wheel may leave and come back more than once)
  std::int64_t back = resume;
  bool all_back = true;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::string wt = wheel_target(w);
    bool struck = false;  // a wheel that a fault of its own strikes in the window is not a healthy one
    for (const nlohmann::json* q : events.injects()) {
      const std::int64_t m = (*q)["mono_ns"].get<std::int64_t>();
      struck = struck || ((*q)["target"] == wt && m >= t0 && m < judged_end);
    }
    if (struck) {
      continue;
    }
    bool out = false;
    bool wheel_out = false;
    std::int64_t last_in = 0;
    for (const auto& x2 : events.all()) {
      const std::string ev = x2.value("event", "");
      const std::int64_t m = x2["mono_ns"].get<std::int64_t>();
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
    const std::int64_t safe_at = events.first_after("wheel_safe_state", wt, t0, judged_end);
    const std::int64_t commanded = safe_at > 0 ? events.first_after("wheel_commanded", wt, safe_at, search_end) : 0;
    if (out || (safe_at > 0 && commanded == 0)) {
      all_back = false;
    }
    back = std::max({back, last_in, commanded});
    excluded += wheel_out ? 1 : 0;
  }
  f["healthy_wheels_excluded"] = excluded;
  f["healthy_wheel_exclusions"] = episodes;
  f["full_allocation_after_resume_ms"] = num(all_back ? ms(back, resume) : kNaN);
}

/// The report's distributions over the faults: n, p50, p99, max of each latency and peak that is a number.
nlohmann::json distributions(const nlohmann::json& faults) {
  std::map<std::string, std::vector<double>> dist;
  for (const auto& f : faults) {
    for (const char* key : {"exclusion_ms", "liveliness_loss_ms", "reported_ms", "rejoin_ms", "detection_reaction_ms",
                            "peak_yaw_rate_error_rad_s", "peak_lateral_deviation_m", "peak_speed_error_kmh",
                            "peak_fx_unallocated_n", "peak_mz_unallocated_nm", "zero_torque_after_last_command_ms",
                            "full_allocation_after_resume_ms", "own_stall_ms", "safe_state_after_last_command_ms"}) {
      if (f.contains(key) && f[key].is_number()) {
        dist[key].push_back(f[key].get<double>());
      }
    }
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [k, v] : dist) {
    out[k] = {{"n", v.size()},
              {"p50", num(percentile(v, 0.5))},
              {"p99", num(percentile(v, 0.99))},
              {"max", num(percentile(v, 1.0))}};
  }
  return out;
}

/// Before the first fault: the same peaks with every wheel (a reference); null without a fault or with less than
/// 0.2 s of run between 0.5 s and the first fault.
nlohmann::json baseline(const FaultEvents& events, const TraceView& trace) {
  if (events.injects().empty()) {
    return nullptr;
  }
  const double t1 = events.run_s((*events.injects().front())["mono_ns"].get<std::int64_t>());
  if (t1 <= 0.7) {
    return nullptr;
  }
  const Peaks p = peaks(trace, 0.5, t1);
  return {{"from_s", 0.5},
          {"to_s", t1},
          {"peak_yaw_rate_error_rad_s", num(p.yaw_err)},
          {"peak_lateral_deviation_m", num(p.lat_dev)},
          {"peak_speed_error_kmh", num(p.speed_err_kmh)},
          {"peak_fx_unallocated_n", num(p.fx_un)},
          {"peak_mz_unallocated_nm", num(p.mz_un)}};
}

}  // namespace

double command_timeout_ms(double dt_s) {
  return kCommandTimeoutPeriods * dt_s * 1e3;
}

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

TraceView view_trace(const Trace& trace, const std::optional<LanePath>& path) {
  TraceView v;
  v.t = trace.col("t_s");
  v.yaw_rate = trace.col("yaw_rate_rad_s");
  v.yaw_rate_ref = trace.col("yaw_rate_ref_rad_s");
  v.vx = trace.col("vx_m_s");
  v.vx_ref = trace.col("vx_ref_m_s");
  v.fx_unallocated = trace.col("fx_unallocated_n");
  v.mz_unallocated = trace.col("mz_unallocated_nm");
  v.x = trace.col("x_m");
  v.y = trace.col("y_m");
  v.path = &path;
  v.ok = v.t != nullptr && v.yaw_rate != nullptr && v.yaw_rate_ref != nullptr && v.vx != nullptr &&
         v.vx_ref != nullptr && v.fx_unallocated != nullptr && v.mz_unallocated != nullptr && v.x != nullptr &&
         v.y != nullptr && !v.t->empty();
  return v;
}

Peaks peaks(const TraceView& tv, double t0, double t1) {
  Peaks p;
  if (!tv.ok) {
    return p;
  }
  const std::vector<double>& t = *tv.t;
  const std::vector<double>& r = *tv.yaw_rate;
  const std::vector<double>& rr = *tv.yaw_rate_ref;
  const std::vector<double>& vx = *tv.vx;
  const std::vector<double>& vr = *tv.vx_ref;
  const std::vector<double>& fxu = *tv.fx_unallocated;
  const std::vector<double>& mzu = *tv.mz_unallocated;
  const std::optional<LanePath>& path = *tv.path;
  const auto lo = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0) - t.begin());
  double n = 0, sf = 0, sm = 0, sv = 0;
  for (std::size_t i = lo; i < t.size() && t[i] < t1; ++i) {
    auto mx = [](double& a, double b) { a = std::isfinite(a) ? std::max(a, b) : b; };
    mx(p.yaw_err, std::abs(r[i] - rr[i]));
    mx(p.speed_err_kmh, std::abs(vr[i] - vx[i]) * 3.6);
    mx(p.fx_un, std::abs(fxu[i]));
    mx(p.mz_un, std::abs(mzu[i]));
    if (path) {
      mx(p.lat_dev, std::abs((*tv.y)[i] - path->y_m((*tv.x)[i])));
    }
    sf += std::abs(fxu[i]);
    sm += std::abs(mzu[i]);
    sv += std::abs(vr[i] - vx[i]) * 3.6;
    n += 1;
  }
  if (n > 0) {
    p.fx_un_mean = sf / n;
    p.mz_un_mean = sm / n;
    p.speed_err_mean_kmh = sv / n;
  }
  return p;
}

FaultEvents::FaultEvents(const std::vector<nlohmann::json>& events) : events_(events) {
  for (const auto& e : events_) {
    const std::string ev = e.value("event", "");
    if (ev == "run_start") {
      epoch_ns_ = e["epoch_mono_ns"].get<std::int64_t>();
    } else if (ev == "inject") {
      injects_.push_back(&e);
    }
  }
}

std::int64_t FaultEvents::first_after(const std::string& event, const std::string& target, std::int64_t from,
                                      std::int64_t to) const {
  for (const auto& e : events_) {
    if (e.value("event", "") == event && e.value("target", "") == target) {
      const std::int64_t m = e["mono_ns"].get<std::int64_t>();
      if (m >= from && m < to) {
        return m;
      }
    }
  }
  return 0;
}

std::map<std::string, std::vector<std::int64_t>> liveliness_losses(const CampaignRecords& records) {
  std::map<std::string, std::vector<std::int64_t>> losses;
  const nlohmann::json& summary = records.summary;
  if (records.have_summary && summary.contains("realtime") && summary["realtime"].contains("allocator_wheels")) {
    for (const auto& [w, v] : summary["realtime"]["allocator_wheels"]["wheels"].items()) {
      for (const auto& l : v.value("loss_events", nlohmann::json::array())) {
        losses["wheel-" + w].push_back(l["stamp_ns"].get<std::int64_t>());
      }
    }
  }
  return losses;
}

nlohmann::json judge_fault(const CampaignRecords& records, const FaultEvents& events,
                           const std::map<std::string, std::vector<std::int64_t>>& losses, const TraceView& trace,
                           std::size_t k, const ReportOptions& options) {
  const std::vector<const nlohmann::json*>& injects = events.injects();
  const nlohmann::json& e = *injects[k];
  const double dt = records.dt_s;
  const std::string kind = e["fault"].get<std::string>();
  const std::string target = e["target"].get<std::string>();
  const std::int64_t t0 = e["mono_ns"].get<std::int64_t>();
  const std::int64_t next = k + 1 < injects.size() ? (*injects[k + 1])["mono_ns"].get<std::int64_t>() : INT64_MAX;
  const std::int64_t wend = std::min(next, t0 + static_cast<std::int64_t>(options.window_s * 1e9));
  // A fault's own detection is looked for until the next fault on the same target (at most 2 s): a later
  // exclusion is another fault's, or the machine's.
  std::int64_t next_same = INT64_MAX;
  for (std::size_t q = k + 1; q < injects.size(); ++q) {
    if ((*injects[q])["target"] == target) {
      next_same = (*injects[q])["mono_ns"].get<std::int64_t>();
      break;
    }
  }
  const std::int64_t search_end = std::min(next_same, t0 + 2'000'000'000);
  nlohmann::json f = {{"index", e["index"]}, {"fault", kind},       {"target", target},
                      {"pid", e["pid"]},     {"run_s", e["run_s"]}, {"step", e["step"]}};
  double excl = kNaN, live = kNaN, rep = kNaN, rejoin = kNaN, zero_ms = kNaN;
  if (wheel_index(target) >= 0) {
    judge_wheel(f, events, losses, e, t0, search_end, excl, live, rep, rejoin);
  } else {
    zero_ms = judge_other_service(f, records, events, t0, search_end);
    if (kind == "stop") {
      judge_stop(f, records, events, e, t0, search_end);
    }
  }
  const double run_end_s = trace.ok ? trace.t->back() + dt : 1e9;
  const Peaks p = peaks(trace, events.run_s(t0), std::min(events.run_s(wend), run_end_s));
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
  f["window_s"] = std::min(events.run_s(wend), run_end_s) - events.run_s(t0);
  return f;
}

nlohmann::json campaign_metrics(const CampaignRecords& records, const ReportOptions& options) {
  const FaultEvents events(records.log.events);
  const TraceView trace = view_trace(records.trace, records.path);
  const auto losses = liveliness_losses(records);
  nlohmann::json per = nlohmann::json::array();
  int expected_detect = 0, detected = 0, restarts = 0, rejoined = 0;
  int other_stops = 0, healthy_excluded = 0, other_stops_back = 0;
  for (std::size_t k = 0; k < events.injects().size(); ++k) {
    nlohmann::json f = judge_fault(records, events, losses, trace, k, options);
    if (wheel_index(f["target"].get<std::string>()) >= 0) {
      ++expected_detect;
      detected += f["detected"].get<bool>() ? 1 : 0;
      if (f.contains("rejoined")) {
        ++restarts;
        rejoined += f["rejoined"].get<bool>() ? 1 : 0;
      }
    }
    if (f.contains("healthy_wheels_excluded")) {
      ++other_stops;
      healthy_excluded += f["healthy_wheels_excluded"].get<int>();
      other_stops_back += f["full_allocation_after_resume_ms"].is_number() ? 1 : 0;
    }
    per.push_back(std::move(f));
  }
  const nlohmann::json& chaos = records.chaos;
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
  const nlohmann::json& summary = records.summary;
  const bool have_summary = records.have_summary;
  const bool record_complete =
      have_summary && summary.contains("recorder") && summary["recorder"].value("complete", false);
  // Every step recorded, in order (steps recorded without a killed wheel are the experiment, not a gap).
  const bool steps_recorded =
      have_summary && summary.contains("recorder") &&
      summary["recorder"].value("steps_recorded", 0ULL) == summary["recorder"].value("steps_expected", 1ULL) &&
      summary["recorder"].value("samples_out_of_order", 1ULL) == 0;
  const nlohmann::json& campaign = records.campaign;
  const std::size_t bad_rows = records.trace.bad_rows;
  const std::size_t bad_lines = records.log.bad_lines;
  return {{"campaign", campaign["name"]},
          {"scenario", campaign["system"]["scenario"]},
          {"strategy", campaign["system"]["strategy"]},
          {"random_seed", campaign.value("random_seed", nlohmann::json(nullptr))},
          {"faults_planned", campaign["faults"].size()},
          {"faults_injected", events.injects().size()},
          {"faults", per},
          {"baseline_before_faults", baseline(events, trace)},
          {"distributions", distributions(per)},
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
          {"every_step_recorded", steps_recorded},
          {"trace_rows", records.trace.rows},
          {"trace_bad_rows", bad_rows},
          {"fault_log_bad_lines", bad_lines},
          {"incomplete_records",
           (have_summary ? 0 : 1) + (steps_recorded ? 0 : 1) + (bad_rows > 0 ? 1 : 0) + (bad_lines > 0 ? 1 : 0)},
          {"load_average", chaos.value("load_average", nlohmann::json(nullptr))},
          {"rss_growth_kb_max", rss_growth_max},
          {"rss_growth_worst", rss_worst},
          {"fd_growth_max", fd_growth_max},
          {"ftti_ms", kFttiMs}};
}

}  // namespace ev4wd::chaos

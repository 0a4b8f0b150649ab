#include "report_render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "report_metrics.hpp"

namespace ev4wd::chaos {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

/// `f[k]` with `prec` decimals, "-" if it is not a number.
std::string field(const nlohmann::json& f, const char* k, int prec) {
  return f[k].is_number() ? fmt_num(f[k].get<double>(), prec) : std::string("-");
}

double number_or_nan(const nlohmann::json& v) {
  return v.is_number() ? v.get<double>() : kNaN;
}

void write_verdict(std::ostream& md, const CampaignRecords& records, const nlohmann::json& rep) {
  const nlohmann::json& chaos = records.chaos;
  const int other_stops = rep["stops_of_other_services"].get<int>();
  md << "\n\n## Verdict\n\n";
  md << "| check | value |\n| --- | --- |\n";
  md << "| faults injected / planned | " << rep["faults_injected"] << " / " << rep["faults_planned"] << " |\n";
  md << "| wheel faults detected | " << rep["wheel_faults_detected"] << " / " << rep["wheel_faults"] << " |\n";
  md << "| restarts and hangs taken back | " << rep["rejoined"] << " / " << rep["restarts_and_stops"] << " |\n";
  if (other_stops > 0) {
    md << "| stops of other services: back in full allocation / stops | "
       << rep["stops_of_other_services_back_in_full_allocation"] << " / " << other_stops << " |\n";
    md << "| healthy wheels excluded because of another service's stop (must be 0) | "
       << rep["healthy_wheels_excluded_by_other_stops"] << " |\n";
  }
  md << "| processes left running | " << chaos["leftover_processes"].size() << " |\n";
  md << "| crashes (exits nobody caused) | " << chaos["crashes"].size() << " |\n";
  md << "| incomplete records | " << rep["incomplete_records"] << " (summary "
     << (rep["summary_present"].get<bool>() ? "present" : "MISSING")
     << ", every step recorded in order: " << (rep["every_step_recorded"].get<bool>() ? "yes" : "NO") << ", recorder "
     << (rep["record_complete"].get<bool>() ? "complete" : "not complete (e.g. steps recorded without a lost wheel)")
     << ", " << records.trace.bad_rows << " bad trace rows, " << records.log.bad_lines << " bad log lines) |\n";
  md << "| run ended by | " << (rep["run_fault"].is_string() ? rep["run_fault"].get<std::string>() : "its end")
     << " |\n";
  const std::string rss_worst = rep["rss_growth_worst"].get<std::string>();
  md << "| largest RSS growth of a process | " << rep["rss_growth_kb_max"] << " kB"
     << (rss_worst.empty() ? "" : " (" + rss_worst + ")") << " |\n";
  md << "| largest descriptor growth of a process | " << rep["fd_growth_max"] << " |\n";
  if (rep["load_average"].is_object()) {
    md << "| machine load (1 min average) at start / end | " << rep["load_average"]["start"] << " / "
       << rep["load_average"]["end"] << " |\n";
  }
  md << "\n";
}

void write_per_fault(std::ostream& md, const nlohmann::json& rep, const ReportOptions& ro) {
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
  for (const auto& f : rep["faults"]) {
    md << "| " << f["index"] << " | " << f["fault"].get<std::string>() << " | " << f["target"].get<std::string>()
       << " | " << fmt_num(f["run_s"].get<double>(), 3) << " | " << field(f, "exclusion_ms", 1) << " | "
       << field(f, "liveliness_loss_ms", 1) << " | " << field(f, "reported_ms", 1) << " | "
       << field(f, "detection_reaction_ms", 1) << " | " << field(f, "ftti_margin_ms", 1) << " | "
       << field(f, "rejoin_ms", 0) << " | " << field(f, "peak_yaw_rate_error_rad_s", 4) << " | "
       << field(f, "peak_lateral_deviation_m", 3) << " | " << field(f, "peak_speed_error_kmh", 2) << " | "
       << field(f, "peak_fx_unallocated_n", 0) << " | " << field(f, "peak_mz_unallocated_nm", 0) << " |\n";
    if (f.contains("wheels_at_zero_torque")) {
      md << "|  | (" << f["wheels_at_zero_torque"] << " wheels at zero torque "
         << field(f, "zero_torque_after_last_command_ms", 1)
         << " ms after the allocator's last command) | | | | | | | | | | | | | |\n";
    }
  }
}

void write_stops(std::ostream& md, const CampaignRecords& records, const nlohmann::json& rep) {
  md << "\n## Stops of other services\n\nA stop (SIGSTOP, then SIGCONT) of the allocator, the plant, motion or the "
        "recorder: the stall the stopped service measured itself (summary.json `realtime.own_stalls`, its steps), "
        "whether the launcher reported it hung, the wheels in their safe state and how long after the allocator's "
        "last command (the command timeout is "
     << fmt_num(command_timeout_ms(records.dt_s), 0)
     << " ms, plus the wheel's tick), the healthy wheels left out of the allocation from the stop to "
     << fmt_num(kStopJudgedMs, 0)
     << " ms after SIGCONT (must be 0), and the time from SIGCONT until every wheel was allocated and, if it had "
        "gone to its safe state, commanded again (its WheelState).\n\n";
  md << "| # | target | t s | own stall ms (steps) | hang reported | wheels in safe state | safe state after last "
        "command ms | healthy wheels excluded | full allocation after SIGCONT ms |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& f : rep["faults"]) {
    if (!f.contains("healthy_wheels_excluded")) {
      continue;
    }
    std::string steps;
    if (f.contains("own_stall_steps")) {
      steps = " (" + std::to_string(f["own_stall_steps"][0].get<std::uint64_t>()) + " - " +
              std::to_string(f["own_stall_steps"][1].get<std::uint64_t>()) + ")";
    }
    md << "| " << f["index"] << " | " << f["target"].get<std::string>() << " | " << fmt_num(f["run_s"].get<double>(), 3)
       << " | " << field(f, "own_stall_ms", 1) << steps << " | " << (f["hang_reported"].get<bool>() ? "yes" : "no")
       << " | " << f["wheels_in_safe_state"] << " | " << field(f, "safe_state_after_last_command_ms", 1) << " | "
       << f["healthy_wheels_excluded"] << " | " << field(f, "full_allocation_after_resume_ms", 1) << " |\n";
  }
}

void write_baseline(std::ostream& md, const nlohmann::json& baseline) {
  md << "\nBefore the first fault (" << fmt_num(baseline["from_s"].get<double>(), 1) << " - "
     << fmt_num(baseline["to_s"].get<double>(), 2) << " s, every wheel): peak yaw-rate error "
     << field(baseline, "peak_yaw_rate_error_rad_s", 4) << " rad/s, lateral deviation "
     << field(baseline, "peak_lateral_deviation_m", 3) << " m, speed error "
     << field(baseline, "peak_speed_error_kmh", 2) << " km/h.\n";
}

void write_distributions(std::ostream& md, const nlohmann::json& distributions) {
  md << "\n## Over the campaign\n\n| quantity | n | p50 | p99 | max |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& [k, v] : distributions.items()) {
    md << "| " << k << " | " << v["n"] << " | " << field(v, "p50", 4) << " | " << field(v, "p99", 4) << " | "
       << field(v, "max", 4) << " |\n";
  }
}

void write_processes(std::ostream& md, const nlohmann::json& processes) {
  md << "\n## Processes (RSS and descriptors from /proc, sampled while they ran)\n\n";
  md << "Growth: from a sample once the process had run 2 s (and the run 5 s) to its last sample.\n\n";
  md << "| service | pid | started by chaos | observed s | RSS first kB | RSS at base kB | RSS last kB | growth kB | "
        "fds first | fds last | fd growth | exit |\n";
  md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : processes) {
    md << "| " << p["service"].get<std::string>() << " | " << p["pid"] << " | "
       << (p["started_by_chaos"].get<bool>() ? "yes" : "no") << " | " << fmt_num(p["observed_s"].get<double>(), 1)
       << " | " << p["rss_kb_first"] << " | " << p["rss_kb_base"] << " | " << p["rss_kb_last"] << " | "
       << p["rss_growth_kb"] << " | " << p["fd_first"] << " | " << p["fd_last"] << " | " << p["fd_growth"] << " | "
       << (p.contains("exit") ? p["exit"].get<std::string>() : "-") << " |\n";
  }
}

}  // namespace

std::string write_plots(const std::string& dir, const CampaignRecords& records, const nlohmann::json& rep) {
  const TraceView tv = view_trace(records.trace, records.path);
  if (!tv.ok) {
    return "no trace: no plots";
  }
  const nlohmann::json& campaign = records.campaign;
  const std::string data = dir + "/report-trace.dat";
  {
    std::ofstream d(data);
    const std::vector<double>& t = *tv.t;
    const std::size_t stride = std::max<std::size_t>(1, t.size() / 20000);
    const auto* wa = records.trace.col("wheels_allocated");
    for (std::size_t i = 0; i < t.size(); i += stride) {
      const double lat = records.path ? (*tv.y)[i] - records.path->y_m((*tv.x)[i]) : 0.0;
      const auto mask = wa != nullptr ? static_cast<unsigned>((*wa)[i]) : 15U;
      d << t[i] << ' ' << (*tv.yaw_rate)[i] - (*tv.yaw_rate_ref)[i] << ' ' << ((*tv.vx_ref)[i] - (*tv.vx)[i]) * 3.6
        << ' ' << (*tv.fx_unallocated)[i] << ' ' << (*tv.mz_unallocated)[i] << ' ' << lat << ' '
        << __builtin_popcount(mask & 15U) << '\n';
    }
  }
  {
    std::ofstream d(dir + "/report-latency.dat");
    for (const auto& f : rep["faults"]) {
      d << f["index"].get<int>() << ' ' << number_or_nan(f["exclusion_ms"]) << ' '
        << number_or_nan(f["liveliness_loss_ms"]) << ' ' << number_or_nan(f["rejoin_ms"]) << '\n';
    }
  }
  std::ofstream gp(dir + "/report.gp");
  gp << "set terminal pngcairo size 1200,1000 font ',10'\nset output '" << dir << "/report-trace.png'\n";
  gp << "set lmargin 12\nset multiplot layout 5,1 title 'Campaign " << campaign["name"].get<std::string>() << " ("
     << campaign["system"]["scenario"].get<std::string>() << ", " << campaign["system"]["strategy"].get<std::string>()
     << "): faults marked'\nset grid\nunset key\n";
  for (const auto& f : rep["faults"]) {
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
    return "gnuplot failed or is missing (see report-gnuplot.log): no plots";
  }
  return "";
}

void write_markdown(const std::string& path, const CampaignRecords& records, const nlohmann::json& rep,
                    const ReportOptions& options, const std::string& plot_note) {
  const nlohmann::json& campaign = records.campaign;
  std::ofstream md(path);
  md << "# Fault campaign `" << campaign["name"].get<std::string>() << "`\n\n";
  md << "Generated by `ev4wd-chaos report` from this directory's records (faults.jsonl, chaos.json, run/summary.json, "
        "run/trace.csv). System: "
     << campaign["system"]["scenario"].get<std::string>() << ", strategy "
     << campaign["system"]["strategy"].get<std::string>() << ", real time.";
  if (rep["random_seed"].is_number()) {
    md << " Random campaign, seed " << rep["random_seed"] << ".";
  }
  write_verdict(md, records, rep);
  write_per_fault(md, rep, options);
  if (rep["stops_of_other_services"].get<int>() > 0) {
    write_stops(md, records, rep);
  }
  if (rep["baseline_before_faults"].is_object()) {
    write_baseline(md, rep["baseline_before_faults"]);
  }
  write_distributions(md, rep["distributions"]);
  write_processes(md, records.chaos["processes"]);
  if (!plot_note.empty()) {
    md << "\n" << plot_note << "\n";
  } else if (options.plots) {
    md << "\n![trace](report-trace.png)\n\n![latencies](report-latency.png)\n";
  }
}

}  // namespace ev4wd::chaos

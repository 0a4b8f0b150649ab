// The text of a report (top's screen): render_text over the JSON report.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "spy.hpp"

namespace ev4wd::spy {

namespace {

double num(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return j[key].get<double>();
}

std::string str(const nlohmann::json& j, const char* key, const char* fallback = "-") {
  if (!j.is_object() || !j.contains(key)) {
    return fallback;
  }
  const auto& v = j[key];
  if (v.is_string()) {
    return v.get<std::string>();
  }
  if (v.is_boolean()) {
    return v.get<bool>() ? "yes" : "no";
  }
  if (v.is_number_unsigned()) {
    return std::to_string(v.get<std::uint64_t>());
  }
  if (v.is_number_integer()) {
    return std::to_string(v.get<std::int64_t>());
  }
  if (v.is_number()) {
    return fmt::format("{:.4g}", v.get<double>());
  }
  return fallback;
}

/// A number with `digits` decimals, "-" when absent (or null: NaN in JSON).
std::string fixed(const nlohmann::json& j, const char* key, int digits) {
  const double v = num(j, key);
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "-";
}

std::string names(const nlohmann::json& j, const char* key, const char* none) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_array()) {
    return "-";
  }
  return join_names(j[key].get<std::vector<std::string>>(), none);
}

}  // namespace

std::string render_text(const nlohmann::json& r) {
  std::string o;
  const auto& spy = r["spy"];
  o += fmt::format("== ev4wd-spy  report {}  t {:.2f} s  interval {:.2f} s{} ==\n", str(spy, "report"), num(spy, "t_s"),
                   num(spy, "interval_s"), spy.value("final", false) ? "  (final)" : "");
  if (r.contains("run_control")) {
    const auto& rc = r["run_control"];
    const auto& last = rc["last"];
    if (last.is_object()) {
      o += fmt::format("run       {} {}  run {}  steps {}..{}  dt {} s", str(last, "command"), str(last, "clock"),
                       str(last, "run_id"), str(last, "first_step"), str(last, "last_step"), str(last, "dt_s"));
    } else {
      o += "run       (no RunControl seen)";
    }
    std::string seen;
    for (const auto& c : rc["seen"]) {
      seen += (seen.empty() ? "" : ", ") + str(c, "command");
    }
    o += seen.empty() ? "\n" : "  seen: " + seen + "\n";
  }
  if (r.contains("services")) {
    o += fmt::format("{:<12} {:<16} {:<9} {:>10} {:>6} {:>7}\n", "service", "process", "state", "last_step", "fault",
                     "writer");
    for (const auto& [k, s] : r["services"].items()) {
      o += fmt::format("{:<12} {:<16} {:<9} {:>10} {:>6} {:>7}\n", k, str(s, "process"), str(s, "state"),
                       str(s, "last_step_done"), str(s, "fault_code"), str(s, "writer"));
    }
  }
  if (r.contains("wheels")) {
    o += fmt::format("{:<5} {:<6} {:>8} {:>9} {:>9} {:>8} {:>8} {:>8} {:>7} {:>9} {:>8} {:>6} {:>5}  {}\n", "wheel",
                     "alive", "step", "torque_nm", "omega_r/s", "i_d_a", "i_q_a", "cmd_step", "mode", "cmd_nm",
                     "lat_us", "misses", "lost", "health");
    for (const auto& [w, s] : r["wheels"].items()) {
      const nlohmann::json c = s.contains("command") ? s["command"] : nlohmann::json::object();
      o += fmt::format("{:<5} {:<6} {:>8} {:>9} {:>9} {:>8} {:>8} {:>8} {:>7} {:>9} {:>8} {:>6} {:>5}  {}\n", w,
                       str(s, "liveliness"), str(s, "step"), fixed(s, "torque_nm", 2), fixed(s, "omega_m_rad_s", 2),
                       fixed(s, "i_d_a", 2), fixed(s, "i_q_a", 2), str(c, "step"), str(c, "mode"),
                       fixed(c, "torque_nm", 2), fixed(s, "loop_latency_us", 1), str(s, "deadline_misses"),
                       str(s, "steps_lost"), names(s, "health_names", "ok"));
    }
  }
  if (r.contains("allocator")) {
    const auto& a = r["allocator"];
    if (a.is_object()) {
      o += fmt::format(
          "allocator step {}  status {} (interval: {})  wheels alive {}  solve {} us (interval max {})  iterations {}"
          "  unallocated fx {} N  mz {} N m\n",
          str(a, "step"), names(a, "status_names", "ok"), names(a, "status_seen_names", "ok"), str(a, "wheels_alive"),
          fixed(a, "solve_time_us", 1), fixed(a, "solve_time_us_max", 1), str(a, "iterations"),
          fixed(a, "fx_unallocated_n", 2), fixed(a, "mz_unallocated_nm", 2));
    } else {
      o += "allocator (no AllocatorStatus seen)\n";
    }
  }
  if (r.contains("vehicle")) {
    const auto& v = r["vehicle"];
    if (v.is_object()) {
      o += fmt::format(
          "vehicle   step {}  t {:.3f} s  vx {:.3f} m/s  vy {:.3f} m/s  yaw rate {:.4f} rad/s  x {:.2f} m  y {:.2f} m"
          "  yaw {:.4f} rad\n",
          str(v, "step"), num(v, "t_s"), num(v, "vx_m_s"), num(v, "vy_m_s"), num(v, "yaw_rate_rad_s"), num(v, "x_m"),
          num(v, "y_m"), num(v, "yaw_rad"));
    } else {
      o += "vehicle   (no VehicleState seen)\n";
    }
  }
  if (r.contains("demand")) {
    const auto& d = r["demand"];
    if (d.is_object()) {
      o += fmt::format(
          "demand    step {}  fx {:.1f} N  mz {:.1f} N m  vx ref {:.3f} m/s  yaw rate ref {:.4f} rad/s  finished {}\n",
          str(d, "step"), num(d, "fx_total_n"), num(d, "mz_nm"), num(d, "vx_ref_m_s"), num(d, "yaw_rate_ref_rad_s"),
          str(d, "finished"));
    } else {
      o += "demand    (no MotionDemand seen)\n";
    }
  }
  o += fmt::format("{:<16} {:>7} {:>8} {:>10} {:>6} {:>8} {:>8} {:>12}\n", "topic", "writers", "samples", "rate_hz",
                   "gaps", "lost", "invalid", "incompatible");
  for (const auto& [k, t] : r["topics"].items()) {
    o += fmt::format("{:<16} {:>7} {:>8} {:>10.1f} {:>6} {:>8} {:>8} {:>12}\n", k, str(t, "writers"), str(t, "samples"),
                     num(t, "rate_hz"), str(t, "gaps"), str(t, "steps_lost"), str(t, "invalid"),
                     str(t, "incompatible_writers", "0"));
  }
  return o;
}

}  // namespace ev4wd::spy

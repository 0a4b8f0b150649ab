#include "sim/summary.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "alloc/status_bits.hpp"

namespace ev4wd {

nlohmann::json make_summary(const SummaryMeta& meta, const Ledger& ledger) {
  const EnergyTotals& e = ledger.energy();
  const TrackingTotals& t = ledger.tracking();
  const TorqueExtremes& q = ledger.torques();
  const Percentiles st = ledger.solve_time_us();
  nlohmann::json j;
  j["schema"] = "ev4wd-summary/1";
  j["scenario"] = meta.scenario;
  j["strategy"] = meta.strategy;
  j["vehicle"] = meta.vehicle;
  j["vehicle_fingerprint"] = meta.vehicle_fingerprint;
  j["mode"] = meta.mode;
  j["ts_s"] = meta.ts_s;
  j["steps"] = ledger.steps();
  j["sim_time_s"] = static_cast<double>(ledger.steps()) * meta.ts_s;
  j["wall_s"] = meta.wall_s;
  j["realtime_factor"] = meta.wall_s > 0.0 ? static_cast<double>(ledger.steps()) * meta.ts_s / meta.wall_s : 0.0;
  j["energy_kj"] = e.in_j / 1e3;
  j["energy_drawn_kj"] = e.in_positive_j / 1e3;
  j["energy_regenerated_kj"] = std::abs(e.in_negative_j) / 1e3;
  j["losses_kj"] = {{"copper", e.copper_j / 1e3},
                    {"iron", e.iron_j / 1e3},
                    {"inverter", e.inverter_j / 1e3},
                    {"series_resistor", e.series_j / 1e3},
                    {"tire_slip_long", e.slip_long_j / 1e3},
                    {"tire_slip_lat", e.slip_lat_j / 1e3}};
  j["resistance_kj"] = {{"drag", e.drag_j / 1e3}, {"rolling", e.rolling_j / 1e3}};
  j["stored_change_kj"] = {{"kinetic", e.kinetic_change_j() / 1e3}, {"magnetic", e.magnetic_change_j / 1e3}};
  j["motor_mech_kj"] = e.motor_mech_j / 1e3;
  j["energy_balance_residual_kj"] = e.balance_residual_j() / 1e3;
  j["energy_balance_rel_error"] = e.balance_rel_error();
  j["tracking_sse"] = {{"vx", t.sse_vx_m2_s2}, {"yaw_rate", t.sse_yaw_rate_rad2_s2}};
  j["tracking_max_abs"] = {{"vx_kmh", t.max_abs_vx_kmh}, {"yaw_rate", t.max_abs_yaw_rate_rad_s}};
  j["torque_max_nm"] = {{"front_drive", q.front_drive_nm},
                        {"front_regen", q.front_regen_nm},
                        {"rear_drive", q.rear_drive_nm},
                        {"rear_regen", q.rear_regen_nm},
                        {"front_rear_diff_drive", q.max_front_rear_diff_drive_nm},
                        {"front_rear_diff_regen", q.max_front_rear_diff_regen_nm}};
  j["peak_power_kw"] = ledger.peak_power_w() / 1e3;
  j["unallocated_max"] = {{"fx_n", ledger.max_unallocated_fx_n()}, {"mz_nm", ledger.max_unallocated_mz_nm()}};
  j["solve_time_us"] = {{"mean", st.mean}, {"p50", st.p50},           {"p99", st.p99},
                        {"max", st.max},   {"variance", st.variance}, {"solved_steps", ledger.solved_steps()}};
  const Percentiles si = ledger.solve_iterations();
  j["solve_iterations"] = {{"mean", si.mean}, {"p50", si.p50}, {"p99", si.p99}, {"max", si.max}};
  // Seed 001 eqs. 44-45 (the plant integrates F_x (w R - v_x) and -F_y v_y per tire) and Tables V, VII.
  j["tire_slip_energy_j"] = {
      {"longitudinal", e.slip_long_j}, {"lateral", e.slip_lat_j}, {"total", e.slip_long_j + e.slip_lat_j}};
  const WorkloadStats& wl = ledger.workload();
  j["tire_workload_usage"] = {{"mean", wl.mean}, {"max", wl.max}, {"variance", wl.variance()}};
  const WorkloadStats& wq = ledger.workload_sum_sq();
  j["tire_workload_sum_sq"] = {{"mean", wq.mean}, {"max", wq.max}, {"variance", wq.variance()}};
  // Every named bit (alloc/status_bits.hpp), under its name: a key once written is never renamed nor removed.
  j["allocator_status_steps"] = nlohmann::json::object();
  for (const StatusBit& b : kAllocatorStatusBits) {
    j["allocator_status_steps"][std::string(b.name)] = ledger.status_count(b.bit);
  }
  j["wheel_health_wheel_steps"] = nlohmann::json::object();
  for (const StatusBit& b : kWheelHealthBits) {
    j["wheel_health_wheel_steps"][std::string(b.name)] = ledger.wheel_health_count(b.bit);
  }
  return j;
}

nlohmann::json diagnostics_json(const std::vector<std::pair<std::string, double>>& diagnostics) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : diagnostics) {
    j[key] = value;
  }
  return j;
}

void write_json_file(const std::string& path, const nlohmann::json& j) {
  // Same folder (rename is atomic only within one file system), a name of this process's own (two processes may
  // write the same summary: the recorder and the launcher), synced before the rename so that the new name never
  // points at a file whose data is not on disk yet.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const std::string text = j.dump(2) + '\n';
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error(path + ": cannot write " + tmp + ": " + std::strerror(errno));
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(path + ": write failed: " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_err = errno;
  if (::close(fd) != 0 || !synced) {
    const int err = synced ? errno : sync_err;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": write failed: " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename from " + tmp + ": " + std::strerror(err));
  }
}

}  // namespace ev4wd

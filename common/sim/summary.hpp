// summary.json: the contract that results docs, the distributed launcher and later tools read.
// Keys (units in docs/summary-json.md): scenario, strategy, vehicle, steps, sim_time_s, wall_s, energy_kj,
// losses_kj {copper, iron, tire_slip_long, tire_slip_lat, ...}, tracking_sse {vx, yaw_rate},
// tracking_max_abs {vx_kmh, yaw_rate}, energy_balance_rel_error, solve_time_us {mean, p99, max}, and more.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "sim/ledger.hpp"

namespace ev4wd {

struct SummaryMeta {
  std::string scenario;
  std::string strategy;
  std::string vehicle;
  std::string vehicle_fingerprint;
  double ts_s = 1e-3;
  double wall_s = 0.0;
  std::string mode = "single-process";
};

nlohmann::json make_summary(const SummaryMeta& meta, const Ledger& ledger);

/// A strategy's run statistics (AllocationStrategy::diagnostics: name, value) as summary.json's
/// "strategy_diagnostics" object.
nlohmann::json diagnostics_json(const std::vector<std::pair<std::string, double>>& diagnostics);

/// Write JSON to path atomically (temporary file + rename), so a reader never sees half a file.
void write_json_file(const std::string& path, const nlohmann::json& j);

}  // namespace ev4wd

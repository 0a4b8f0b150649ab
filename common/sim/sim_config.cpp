#include "sim/sim_config.hpp"

#include <stdexcept>

#include "params/params_io.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd {

SimConfig make_sim_config(const RunSetup& setup) {
  SimConfig cfg;
  cfg.maneuver = load_maneuver(setup.scenario);
  if (setup.duration_s > 0.0 && setup.duration_s < cfg.maneuver.duration_s) {
    cfg.maneuver.duration_s = setup.duration_s;
  }
  cfg.vehicle_source = setup.vehicle.empty() ? cfg.maneuver.default_vehicle : setup.vehicle;
  cfg.vehicle = vehicle_from_name_or_file(cfg.vehicle_source);
  cfg.strategy = setup.strategy;
  cfg.record_qps_path = setup.record_qps_path;
  cfg.map_path = setup.map_path;
  cfg.wheel.foc.d_axis = setup.d_axis == "loss-min" ? DAxisPolicy::kLossMinimising : DAxisPolicy::kZero;
  for (const std::string& kv : setup.strategy_options) {
    add_strategy_option(cfg.strategy_options, kv);
  }
  cfg.ts_s = setup.period_s;
  return cfg;
}

void add_strategy_option(std::map<std::string, double>& options, const std::string& key_value) {
  const auto eq = key_value.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("--option '" + key_value + "': expected KEY=VALUE");
  }
  const std::string value = key_value.substr(eq + 1);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value.size()) {
    throw std::invalid_argument("--option '" + key_value + "': value is not a number");
  }
  options[key_value.substr(0, eq)] = v;
}

SummaryMeta summary_meta(const SimConfig& cfg, const std::string& strategy, double wall_s) {
  SummaryMeta meta;
  meta.scenario = cfg.maneuver.name;
  meta.strategy = strategy;
  meta.vehicle = cfg.vehicle_source;
  meta.vehicle_fingerprint = params_fingerprint(cfg.vehicle);
  meta.ts_s = cfg.ts_s;
  meta.wall_s = wall_s;
  return meta;
}

}  // namespace ev4wd

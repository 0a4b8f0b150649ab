// What one run is built from: the maneuver, the vehicle, the strategy and its options, the motion controller's and
// the wheel units' parameters. ev4wd-sim and every service build it from the same names (runtime/options.hpp), so
// that every process holds the same numbers. It names no strategy's code: a binary that only reads it (the wheel,
// the recorder, the spy) does not link the solvers.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "control/motion.hpp"
#include "control/wheel_unit.hpp"
#include "model/vehicle_params.hpp"
#include "scenario/maneuver.hpp"
#include "sim/summary.hpp"

namespace ev4wd {

struct SimConfig {
  Maneuver maneuver;
  VehicleParams vehicle;
  std::string vehicle_source;  ///< preset name or file, for the summary
  std::string strategy = "even";
  std::map<std::string, double> strategy_options{};  ///< e.g. mpc.horizon
  std::string record_qps_path{};                     ///< non-empty: dump every QP the strategy solves
  std::string map_path{};                            ///< optref map for strategies that need one (map-opt)
  double ts_s = 1e-3;                                ///< control period (1 kHz)
  MotionParams motion;
  WheelUnitParams wheel;
};

/// What a run is named by on a command line (ev4wd-sim's options and every service's): the one builder of SimConfig,
/// so that ev4wd-sim and each process of the distributed system hold the same numbers.
struct RunSetup {
  std::string scenario = "nedc";  ///< built-in name or maneuver file
  std::string vehicle;            ///< preset or YAML file; empty: the scenario's own
  std::string strategy = "even";
  std::vector<std::string> strategy_options;  ///< KEY=VALUE
  std::string map_path;                       ///< optref map (map-opt)
  std::string d_axis = "zero";                ///< zero | loss-min
  double duration_s = 0.0;                    ///< 0 or beyond the maneuver: the whole maneuver
  double period_s = 1e-3;
  std::string record_qps_path;  ///< ev4wd-sim only: dump every QP
};

/// The SimConfig of `setup`: loads the maneuver and the vehicle; throws std::invalid_argument naming a bad option.
SimConfig make_sim_config(const RunSetup& setup);

/// summary.json's meta of a run of `cfg` with strategy `strategy` that took `wall_s` (mode: the caller's).
SummaryMeta summary_meta(const SimConfig& cfg, const std::string& strategy, double wall_s);

/// Parse "KEY=VALUE" (a command-line --option) into options; throws std::invalid_argument naming the text if the
/// form is wrong or the value is not a number.
void add_strategy_option(std::map<std::string, double>& options, const std::string& key_value);

}  // namespace ev4wd

// What one run is built from: the maneuver, the vehicle, the strategy and its options, the motion controller's and
// the wheel units' parameters. ev4wd-sim and every service build it from the same names (runtime/options.hpp), so
// that every process holds the same numbers. It names no strategy's code: a binary that only reads it (the wheel,
// the recorder, the spy) does not link the solvers.
#pragma once

#include <map>
#include <string>

#include "control/motion.hpp"
#include "control/wheel_unit.hpp"
#include "model/vehicle.hpp"
#include "scenario/maneuver.hpp"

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

/// The state of wheel `w` at the start of a run: at rest it is zero; rolling at v0 it is the steady state that
/// holds the speed (each wheel carries a quarter of the resistances). Simulation and the wheel service both use it.
WheelUnitState initial_wheel_state(const WheelUnit& unit, const VehiclePlant& plant, const VehicleParams& vehicle,
                                   double initial_speed_m_s, std::size_t w, const VehicleState& start);

/// Parse "KEY=VALUE" (a command-line --option) into options; throws std::invalid_argument naming the text if the
/// form is wrong or the value is not a number.
void add_strategy_option(std::map<std::string, double>& options, const std::string& key_value);

}  // namespace ev4wd

// The optimiser's view of a vehicle, built from its parameter set (model/vehicle_params.hpp, deploy/params/*.yaml),
// and the fingerprint that data made from it (maps, bounds) records.
#pragma once

#include <string>

#include "model/vehicle_params.hpp"
#include "optref/allocation_problem.hpp"

namespace ev4wd::optref {

/// Drives (motor + inverter + series resistance) per wheel, wheel radius and track from `params`; static loads
/// VehicleParams::static_load_n for the friction limit |T_j / R| <= mu Fz_j.
[[nodiscard]] VehicleSetup vehicle_setup(const VehicleParams& params, double mu = 1.0, bool friction_limit = true);

/// The fingerprint a map or bound made from `params` carries: params_fingerprint (params/presets.hpp).
[[nodiscard]] std::string vehicle_fingerprint(const VehicleParams& params);

}  // namespace ev4wd::optref

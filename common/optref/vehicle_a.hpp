// Embedded defaults until the vehicle parameter files (deploy/, YAML) are wired in: vehicle A with motor set A
// (reference parameters.md; seed 000 Table I), rear pair with seed 000's series power resistors.
#pragma once

#include <string_view>

#include "optref/allocation_problem.hpp"

namespace ev4wd::optref {

struct VehicleAConstants {
  static constexpr double mass_kg = 1110.0;
  static constexpr double lf_m = 1.04;
  static constexpr double lr_m = 1.56;
  static constexpr double track_m = 1.48;
  static constexpr double wheel_radius_m = 0.298;
  static constexpr double rear_series_r_ohm = 0.12;
  static constexpr double gravity_m_s2 = 9.81;
};

/// Placeholder fingerprint of the embedded set (the real one will be the vehicle-parameter hash).
inline constexpr std::string_view kVehicleAFingerprint = "builtin:vehicle-A/motor-set-A/rear-series-0.12";

/// Vehicle A, motor set A on all wheels (MotorParams / InverterParams defaults), series_r_ohm on the rear pair,
/// static axle loads m g lr / L and m g lf / L split equally left / right.
[[nodiscard]] VehicleSetup vehicle_a_setup(double mu = 1.0, bool friction_limit = true,
                                           double rear_series_r_ohm = VehicleAConstants::rear_series_r_ohm);

}  // namespace ev4wd::optref

// Parameters of one vehicle: chassis, resistances, tires and the four electric drives.
// Loaded from deploy/params/*.yaml (params/params_io.hpp), where every number carries its source.
#pragma once

#include <string>

#include "core/types.hpp"
#include "model/pmsm.hpp"
#include "model/tire.hpp"

namespace ev4wd {

struct VehicleParams {
  std::string name = "vehicle-a";
  double mass_kg = 1110.0;
  double iz_kg_m2 = 1343.1;
  double lf_m = 1.04;  ///< CoG to front axle
  double lr_m = 1.56;  ///< CoG to rear axle
  double track_m = 1.48;
  double cg_height_m = 0.54;
  double wheel_radius_m = 0.298;     ///< effective rolling radius
  double wheel_inertia_kg_m2 = 1.0;  ///< wheel + rotor, per wheel
  double drag_coefficient = 0.31;
  double frontal_area_m2 = 2.1;
  double air_density_kg_m3 = 1.2;
  double rolling_coefficient = 0.010;
  double steering_ratio = 16.0;                 ///< steering-wheel angle / road-wheel angle
  double load_transfer_time_constant_s = 0.01;  ///< lag of the quasi-static load transfer (suspension)
  double low_speed_slip_floor_m_s = 0.5;        ///< slip denominators never fall below this (standstill)
  TireParams tire;
  PerWheel<DriveParams> drives{};

  [[nodiscard]] double wheelbase_m() const { return lf_m + lr_m; }
  /// Wheel-centre position in the body frame (x forward, y left), wheels FL, FR, RL, RR.
  [[nodiscard]] double wheel_x_m(std::size_t w) const { return is_front(w) ? lf_m : -lr_m; }
  [[nodiscard]] double wheel_y_m(std::size_t w) const { return is_left(w) ? 0.5 * track_m : -0.5 * track_m; }
  /// Static vertical load of one wheel.
  [[nodiscard]] double static_load_n(std::size_t w) const {
    const double axle = is_front(w) ? lr_m / wheelbase_m() : lf_m / wheelbase_m();
    return 0.5 * mass_kg * kGravity_m_s2 * axle;
  }
  /// Mass plus the translational equivalent of the four wheels' inertia.
  [[nodiscard]] double effective_mass_kg() const {
    return mass_kg + 4.0 * wheel_inertia_kg_m2 / (wheel_radius_m * wheel_radius_m);
  }
};

}  // namespace ev4wd

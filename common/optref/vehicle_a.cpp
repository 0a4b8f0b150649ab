#include "optref/vehicle_a.hpp"

namespace ev4wd::optref {

VehicleSetup vehicle_a_setup(double mu, bool friction_limit, double rear_series_r_ohm) {
  using C = VehicleAConstants;
  VehicleSetup v;
  v.wheel_radius_m = C::wheel_radius_m;
  v.track_m = C::track_m;
  v.mu = mu;
  v.friction_limit = friction_limit;
  const double wheelbase_m = C::lf_m + C::lr_m;
  const double front_wheel_n = 0.5 * C::mass_kg * C::gravity_m_s2 * C::lr_m / wheelbase_m;
  const double rear_wheel_n = 0.5 * C::mass_kg * C::gravity_m_s2 * C::lf_m / wheelbase_m;
  v.fz_n = {front_wheel_n, front_wheel_n, rear_wheel_n, rear_wheel_n};
  v.drives[2].inverter.series_r_ohm = rear_series_r_ohm;
  v.drives[3].inverter.series_r_ohm = rear_series_r_ohm;
  return v;
}

}  // namespace ev4wd::optref

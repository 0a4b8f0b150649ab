// A steady 80 km/h allocation input for direct allocate() calls of the seed 001 strategies (vehicle B).
#pragma once

#include "alloc/strategy.hpp"
#include "model/vehicle_params.hpp"

namespace ev4wd::test_inputs {

/// Straight road (fy_n = 0) or cornering with a total lateral force fy_n shared in proportion to the loads; wheels
/// turning 0.1 % faster than the road, each carrying a quarter of fx_n, torque limits +-540 N m.
inline AllocationInput cruise_input(const VehicleParams& v, double mu, double fy_n, double fx_n, double mz_nm) {
  AllocationInput in;
  in.vx_m_s = 80.0 / 3.6;
  in.mu = mu;
  in.fx_demand_n = fx_n;
  in.mz_demand_nm = mz_nm;
  for (std::size_t w = 0; w < kWheels; ++w) {
    in.fz_n[w] = v.static_load_n(w);
    in.fy_n[w] = fy_n * in.fz_n[w] / (0.25 * v.mass_kg * kGravity_m_s2);
    in.wheels[w].omega_rad_s = in.vx_m_s / v.wheel_radius_m * 1.001;
    in.wheels[w].torque_nm = 0.25 * fx_n * v.wheel_radius_m;
    in.wheels[w].limits = TorqueLimits{540.0, -540.0};
  }
  return in;
}

}  // namespace ev4wd::test_inputs

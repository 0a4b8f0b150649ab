// One sample of seed 001's MPCA problem data, for the tests and the benchmark of the C/GMRES solver.
#pragma once

#include "alloc/mpca_slip_problem.hpp"

namespace ev4wd::test_inputs {

inline constexpr double kSpeed80kmh_m_s = 80.0 / 3.6;

/// A cornering sample at 80 km/h on mu = 0.85: loads shifted to the outer (right) wheels.
inline MpcaSlipData mpca_cornering_data() {
  MpcaSlipData d;
  d.slip_stiffness_n = {70e3, 90e3, 40e3, 55e3};
  d.vertical_load_n = {3800.0, 5200.0, 2000.0, 2900.0};
  d.lateral_force_n = {1500.0, 2300.0, 900.0, 1300.0};
  d.mu = 0.85;
  d.vx_centre_m_s = {kSpeed80kmh_m_s - 0.3, kSpeed80kmh_m_s + 0.3, kSpeed80kmh_m_s - 0.3, kSpeed80kmh_m_s + 0.3};
  for (std::size_t i = 0; i < kWheels; ++i) {
    d.omega_rad_s[i] = d.vx_centre_m_s[i] * 1.01 / 0.308;
  }
  d.omega_dot_rad_s2 = {1.0, 1.0, 1.0, 1.0};
  d.ax_centre_m_s2 = {0.3, 0.3, 0.3, 0.3};
  d.torque_prev_nm = {100.0, 150.0, 80.0, 120.0};
  d.total_torque_nm = 450.0;
  d.yaw_moment_nm = 600.0;
  return d;
}

}  // namespace ev4wd::test_inputs

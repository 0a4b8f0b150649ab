// Vehicle plant physics: coast-down, steady cornering against the linear 2-DOF formula, standstill, balance.
#include <gtest/gtest.h>

#include <cmath>

#include "control/motion.hpp"
#include "model/vehicle.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

constexpr double kTs = 1e-3;

TEST(VehiclePlant, CoastDownDecelerationMatchesDragPlusRollingResistance) {
  const VehicleParams p = vehicle_a();
  const VehiclePlant plant(p);
  VehicleState s = plant.rolling_state(25.0);
  // Let the tire slip settle (no torque), then measure the deceleration around 25 -> 24 m/s.
  for (int k = 0; k < 200; ++k) {
    s = plant.step(s, VehicleInput{}, kTs).next;
  }
  const double v0 = s.vx_m_s;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    s = plant.step(s, VehicleInput{}, kTs).next;
  }
  const double v1 = s.vx_m_s;
  const double v = 0.5 * (v0 + v1);
  const double measured = (v0 - v1) / (n * kTs);
  // Theory: (drag + rolling) / (m + 4 J / R^2); the wheels' inertia decelerates with the car.
  const double drag = 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2 * v * v;
  double rolling = 0.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    rolling += p.rolling_coefficient * plant.vertical_loads_n(-measured, 0.0)[w];
  }
  const double expected = (drag + rolling) / p.effective_mass_kg();
  EXPECT_NEAR(measured, expected, 0.01 * expected);
}

TEST(VehiclePlant, SteadyCorneringYawRateGainMatchesTheLinearTwoDofFormula) {
  const VehicleParams p = vehicle_a();
  const VehiclePlant plant(p);
  const ReferenceModel ref(p);
  const double vx = 15.0;
  const double delta = 0.01;  // road-wheel angle: lateral acceleration about 0.9 m/s^2
  VehicleState s = plant.rolling_state(vx);
  VehicleInput in;
  in.steer_rad = delta;
  for (int k = 0; k < 8000; ++k) {
    // Hold the speed with equal torques (a P law on speed error plus the resistances).
    const double t = p.wheel_radius_m * (0.25 * (plant.drag_force_n(s.vx_m_s) + 110.0) + 200.0 * (vx - s.vx_m_s));
    in.torque_nm = {t, t, t, t};
    s = plant.step(s, in, kTs).next;
  }
  const double expected = ref.steady_state_yaw_rate(s.vx_m_s, delta);
  EXPECT_LT(std::abs(s.vx_m_s * s.yaw_rate_rad_s), 1.5);  // small lateral acceleration
  EXPECT_NEAR(s.yaw_rate_rad_s, expected, 0.02 * expected);
}

TEST(VehiclePlant, StandstillWithTorqueAndWithoutStaysFiniteAndPhysical) {
  const VehiclePlant plant(vehicle_a());
  VehicleState s = plant.rolling_state(0.0);
  for (int k = 0; k < 3000; ++k) {
    s = plant.step(s, VehicleInput{}, kTs).next;
  }
  EXPECT_EQ(s.vx_m_s, 0.0);
  VehicleInput in;
  in.torque_nm = {60.0, 60.0, 60.0, 60.0};
  for (int k = 0; k < 2000; ++k) {
    const VehicleStepResult r = plant.step(s, in, kTs);
    for (std::size_t w = 0; w < kWheels; ++w) {
      ASSERT_TRUE(std::isfinite(r.contact.kappa[w]));
      ASSERT_GE(r.e_slip_long_j, -1e-9);
    }
    s = r.next;
  }
  // 240 N m / 0.298 m = 805 N on 1155 kg effective: about 0.7 m/s^2 less rolling resistance, for 2 s.
  EXPECT_NEAR(s.vx_m_s, 2.0 * (4 * 60.0 / 0.298 - 0.01 * 1110 * 9.80665) / vehicle_a().effective_mass_kg(), 0.05);
}

TEST(VehiclePlant, MechanicalEnergyBalanceClosesOverALaneChangeLikeInput) {
  const VehiclePlant plant(vehicle_a());
  VehicleState s = plant.rolling_state(15.0);
  const double e0 = plant.kinetic_energy_j(s);
  double work = 0.0;
  double dissipated = 0.0;
  for (int k = 0; k < 5000; ++k) {
    VehicleInput in;
    in.steer_rad = 0.05 * std::sin(2.0 * kPi * k * kTs / 3.0);
    const double t = 40.0 * std::sin(2.0 * kPi * k * kTs / 2.0);
    in.torque_nm = {t + 10.0, t - 10.0, t, t};
    const VehicleStepResult r = plant.step(s, in, kTs);
    work += r.e_drive_j;
    dissipated += r.e_slip_long_j + r.e_slip_lat_j + r.e_drag_j + r.e_rolling_j;
    s = r.next;
  }
  const double residual = work - dissipated - (plant.kinetic_energy_j(s) - e0);
  EXPECT_LT(std::abs(residual) / dissipated, 1e-3);
}

}  // namespace
}  // namespace ev4wd

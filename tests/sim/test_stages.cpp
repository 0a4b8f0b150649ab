// The stages of a step (sim/stages.hpp), each on its own: what lands where in the allocator's input, the plant's
// torque check, the DC-bus energy. The services and Simulation::step call these; the lockstep equality tests show
// the composition.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "params/presets.hpp"
#include "sim/stages.hpp"

namespace ev4wd {
namespace {

class Stages : public ::testing::Test {
 protected:
  Stages() : vehicle_(vehicle_a()), plant_(vehicle_) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      units_.emplace_back(vehicle_.drives[w], WheelUnitParams{});
    }
  }
  VehicleParams vehicle_;
  VehiclePlant plant_;
  std::vector<WheelUnit> units_;
};

TEST_F(Stages, TheMeasurementCarriesTheLoadsAtThePresentAccelerationsAndTheLastStepsLateralForces) {
  VehicleState s = plant_.rolling_state(20.0);
  s.ax_m_s2 = 1.5;
  s.ay_m_s2 = -2.0;
  WheelContact last{};
  last.fy_n = {100.0, -200.0, 300.0, -400.0};
  const stage::VehicleMeasurement m = stage::measure(plant_, s, last);
  const PerWheel<double> fz = plant_.vertical_loads_n(1.5, -2.0);
  double total = 0.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    EXPECT_EQ(m.fz_n[w], fz[w]);
    EXPECT_EQ(m.last_contact.fy_n[w], last.fy_n[w]);
    total += m.fz_n[w];
  }
  // Load transfer moves the weight between the wheels, it does not change it.
  EXPECT_NEAR(total, vehicle_.mass_kg * kGravity_m_s2, 1e-6 * total);
}

TEST_F(Stages, TheAllocationInputTakesTheDemandTheMeasurementAndTheLimitsAtTheMeasuredSpeed) {
  VehicleState s = plant_.rolling_state(15.0);
  s.vy_m_s = 0.25;
  s.yaw_rate_rad_s = 0.1;
  s.omega_rad_s = {40.0, 41.0, 42.0, 600.0};  // the last one far beyond base speed: field-weakened limits
  WheelContact last{};
  last.fy_n = {10.0, 20.0, 30.0, 40.0};
  MotionDemandOut d;
  d.fx_total_n = 1234.0;
  d.mz_nm = -321.0;
  d.steer_rad = 0.05;
  PerWheel<stage::WheelReport> reports{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    reports[w] = stage::WheelReport{-1.0 - static_cast<double>(w), 2.0 + static_cast<double>(w), 3.0};
  }
  const AllocationInput in = stage::allocation_input(7, 1e-3, 0.4, d, stage::measure(plant_, s, last), reports, units_);
  EXPECT_EQ(in.step, 7U);
  EXPECT_DOUBLE_EQ(in.t_s, 7e-3);
  EXPECT_EQ(in.fx_demand_n, 1234.0);
  EXPECT_EQ(in.mz_demand_nm, -321.0);
  EXPECT_EQ(in.steer_rad, 0.05);
  EXPECT_EQ(in.mu, 0.4);
  EXPECT_EQ(in.vy_m_s, 0.25);
  EXPECT_EQ(in.yaw_rate_rad_s, 0.1);
  for (std::size_t w = 0; w < kWheels; ++w) {
    const WheelFeedback& f = in.wheels[w];
    EXPECT_TRUE(f.alive);
    EXPECT_FALSE(f.torque_fixed);
    EXPECT_EQ(f.i_d_a, reports[w].i_d_a);
    EXPECT_EQ(f.i_q_a, reports[w].i_q_a);
    EXPECT_EQ(f.omega_rad_s, s.omega_rad_s[w]);
    EXPECT_EQ(in.fy_n[w], last.fy_n[w]);
    const TorqueLimits lim = units_[w].circuit().torque_limits(s.omega_rad_s[w]);
    EXPECT_EQ(f.limits.max_nm, lim.max_nm);
    EXPECT_EQ(f.limits.min_nm, lim.min_nm);
  }
  // Field weakening: the wheel spinning far beyond base speed has less torque than the others.
  EXPECT_LT(in.wheels[3].limits.max_nm, 0.5 * in.wheels[0].limits.max_nm);
}

TEST_F(Stages, ThePlantHoldsATorqueBeyondTheDrivesLimitsAndZeroesANonFiniteOne) {
  const TorqueLimits lim{100.0, -80.0};
  const PerWheel<TorqueLimits> limits{lim, lim, lim, lim};
  const PerWheel<double> torque{50.0, 500.0, -500.0, std::numeric_limits<double>::quiet_NaN()};
  const stage::PlantInput p = stage::plant_input(0.02, 0.8, torque, limits);
  EXPECT_EQ(p.vehicle.steer_rad, 0.02);
  EXPECT_EQ(p.vehicle.mu, 0.8);
  EXPECT_FALSE(p.clamped[0]);
  EXPECT_EQ(p.vehicle.torque_nm[0], 50.0);
  EXPECT_TRUE(p.clamped[1]);
  EXPECT_LE(p.vehicle.torque_nm[1], 100.0);
  EXPECT_TRUE(p.clamped[2]);
  EXPECT_GE(p.vehicle.torque_nm[2], -80.0);
  EXPECT_TRUE(p.clamped[3]);
  EXPECT_EQ(p.vehicle.torque_nm[3], 0.0);
}

TEST_F(Stages, TheDcBusEnergyIsTheTerminalEnergyPlusTheInverterLoss) {
  WheelStepOutput o{};
  o.motor.e_in_j = 12.5;
  o.motor.e_inverter_j = 0.75;
  EXPECT_EQ(stage::dc_bus_energy_j(o), 13.25);
  o.motor.e_in_j = -10.0;  // regenerating: the bus receives less than the motor gives back
  EXPECT_EQ(stage::dc_bus_energy_j(o), -9.25);
}

TEST_F(Stages, ARollingStartHoldsItsSpeedAndAStandingStartIsAtRest) {
  const VehicleState start = plant_.rolling_state(25.0);
  const WheelUnitState rolling = initial_wheel_state(units_[0], plant_, vehicle_, 25.0, 0, start);
  // The torque that holds the speed: a quarter of the drag and the wheel's rolling resistance, at the wheel radius.
  const double t = vehicle_.wheel_radius_m *
                   (0.25 * plant_.drag_force_n(25.0) + vehicle_.rolling_coefficient * vehicle_.static_load_n(0));
  EXPECT_NEAR(rolling.torque_mean_nm, t, 1e-6 * t);
  EXPECT_GT(rolling.i_q_meas_a, 0.0);
  const WheelUnitState rest = initial_wheel_state(units_[0], plant_, vehicle_, 0.0, 0, plant_.rolling_state(0.0));
  EXPECT_EQ(rest.torque_mean_nm, 0.0);
  EXPECT_EQ(rest.i_q_meas_a, 0.0);
}

}  // namespace
}  // namespace ev4wd

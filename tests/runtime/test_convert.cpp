// The IDL <-> component conversions (runtime/convert.hpp): doubles pass unchanged, modes map both ways, the wheel's
// powers are its step's energies over the period, from the DC bus (terminal energy plus inverter losses).
#include <gtest/gtest.h>

#include "alloc/strategy.hpp"
#include "runtime/convert.hpp"

namespace ev4wd::svc {
namespace {

constexpr double kTs = 1e-3;

TEST(Convert, AWheelCommandRoundTripsThroughTheIdl) {
  for (const WheelMode m : {WheelMode::kTorque, WheelMode::kVoltage, WheelMode::kSafe}) {
    const WheelCommandIn c{m, 12.5, -3.25, 7.0};
    const ev4wd_WheelCommand s = to_idl(c, 2, 41);
    EXPECT_EQ(s.wheel, 2);
    EXPECT_EQ(s.step, 41U);
    const WheelCommandIn back = to_component(s);
    EXPECT_EQ(back.mode, m);
    EXPECT_EQ(back.torque_nm, c.torque_nm);
    EXPECT_EQ(back.u_d_v, c.u_d_v);
    EXPECT_EQ(back.u_q_v, c.u_q_v);
  }
}

TEST(Convert, TheAllocatorStatusCarriesTheAllocation) {
  AllocationOutput a;
  a.status = alloc_status::kSaturated;
  a.solve_time_us = 42.0;
  a.iterations = 3;
  a.fx_unallocated_n = 100.0;
  a.mz_unallocated_nm = -20.0;
  a.torque_planned_nm = {1.0, 2.0, 3.0, 4.0};
  a.solved = true;
  const ev4wd_AllocatorStatus s = to_idl(a, 9);
  EXPECT_EQ(s.step, 9U);
  EXPECT_EQ(s.status, alloc_status::kSaturated);
  EXPECT_EQ(s.iterations, 3U);
  EXPECT_EQ(s.fx_unallocated_n, 100.0);
  EXPECT_EQ(s.mz_unallocated_nm, -20.0);
  EXPECT_EQ(s.torque_planned_nm[3], 4.0);
  EXPECT_TRUE(s.solved);
  const AllocatorSample x = to_sample(s);
  EXPECT_EQ(x.step, 9U);
  EXPECT_EQ(x.iterations, 3);
  EXPECT_TRUE(x.solved);
  EXPECT_EQ(x.torque_planned_nm[2], 3.0);
}

TEST(Convert, AWheelStatesPowersAreItsEnergiesOverThePeriodFromTheDcBus) {
  WheelUnitState st;
  st.i_d_meas_a = -5.0;
  st.i_q_meas_a = 80.0;
  st.torque_mean_nm = 61.0;
  st.rejected_commands = 2;
  WheelStepOutput o;
  o.motor.e_in_j = 0.9;
  o.motor.e_inverter_j = 0.1;
  o.motor.e_copper_j = 0.05;
  o.motor.e_iron_j = 0.02;
  o.motor.e_series_j = 0.01;
  o.health = wheel_health::kTorqueLimited;
  const TorqueLimits lim{300.0, -250.0};
  const ev4wd_WheelState s = to_idl(st, o, lim, 3, 17, 55.0, kTs);
  EXPECT_EQ(s.wheel, 3);
  EXPECT_EQ(s.step, 17U);
  EXPECT_EQ(s.torque_nm, 61.0);
  EXPECT_EQ(s.omega_m_rad_s, 55.0);
  EXPECT_EQ(s.e_in_j, 0.9 + 0.1);  // terminal energy plus the inverter's losses
  EXPECT_EQ(s.p_in_w, (0.9 + 0.1) / kTs);
  EXPECT_EQ(s.p_copper_w, 0.05 / kTs);
  EXPECT_EQ(s.torque_max_nm, 300.0);
  EXPECT_EQ(s.health, wheel_health::kTorqueLimited);
  EXPECT_EQ(s.rejected_commands, 2U);
  const WheelSample x = to_sample(s, 77);
  EXPECT_EQ(x.writer, 77U);
  EXPECT_EQ(x.e_in_j, s.e_in_j);
  EXPECT_EQ(x.e_inverter_j, 0.1);
  EXPECT_EQ(x.i_q_a, 80.0);
}

TEST(Convert, TheVehicleStateReachesTheModelAndTheRecorderUnchanged) {
  ev4wd_VehicleState v{};
  v.step = 5;
  v.vx_m_s = 22.2;
  v.yaw_rate_rad_s = 0.1;
  v.omega_rad_s[1] = 70.0;
  v.ax_m_s2 = 1.5;
  const VehicleState m = to_model(v);
  EXPECT_EQ(m.vx_m_s, 22.2);
  EXPECT_EQ(m.omega_rad_s[1], 70.0);
  EXPECT_EQ(m.ax_m_s2, 1.5);
  const VehicleSample x = to_sample(v);
  EXPECT_EQ(x.step, 5U);
  EXPECT_EQ(x.yaw_rate_rad_s, 0.1);
  EXPECT_EQ(x.omega_rad_s[1], 70.0);
}

TEST(Convert, ThePlantsVehicleStateIsItsMeasurementAndComesBackUnchanged) {
  stage::VehicleMeasurement m;
  m.state.x_m = 12.5;
  m.state.y_m = -0.25;
  m.state.yaw_rad = 0.01;
  m.state.vx_m_s = 22.2;
  m.state.vy_m_s = 0.3;
  m.state.yaw_rate_rad_s = 0.1;
  m.state.ax_m_s2 = 1.5;
  m.state.ay_m_s2 = -2.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    m.state.omega_rad_s[w] = 70.0 + static_cast<double>(w);
    m.fz_n[w] = 4000.0 + static_cast<double>(w);
    m.last_contact.fx_n[w] = 100.0 * static_cast<double>(w + 1);
    m.last_contact.fy_n[w] = -10.0 * static_cast<double>(w + 1);
    m.last_contact.kappa[w] = 0.01 * static_cast<double>(w + 1);
    m.last_contact.alpha_rad[w] = -0.002 * static_cast<double>(w + 1);
  }
  const ev4wd_VehicleState v = to_idl(m, 7, 7 * kTs, 0.05);
  EXPECT_EQ(v.step, 7U);
  EXPECT_EQ(v.t_s, 7 * kTs);
  EXPECT_EQ(v.steer_rad, 0.05);
  EXPECT_EQ(v.stamp_ns, 0) << "the stamp is the caller's";
  const stage::VehicleMeasurement back = to_measurement(v);
  EXPECT_EQ(back.state.x_m, 12.5);
  EXPECT_EQ(back.state.y_m, -0.25);
  EXPECT_EQ(back.state.yaw_rad, 0.01);
  EXPECT_EQ(back.state.vx_m_s, 22.2);
  EXPECT_EQ(back.state.vy_m_s, 0.3);
  EXPECT_EQ(back.state.yaw_rate_rad_s, 0.1);
  EXPECT_EQ(back.state.ax_m_s2, 1.5);
  EXPECT_EQ(back.state.ay_m_s2, -2.0);
  for (std::size_t w = 0; w < kWheels; ++w) {
    EXPECT_EQ(back.state.omega_rad_s[w], m.state.omega_rad_s[w]) << w;
    EXPECT_EQ(back.fz_n[w], m.fz_n[w]) << w;
    EXPECT_EQ(back.last_contact.fx_n[w], m.last_contact.fx_n[w]) << w;
    EXPECT_EQ(back.last_contact.fy_n[w], m.last_contact.fy_n[w]) << w;
    EXPECT_EQ(back.last_contact.kappa[w], m.last_contact.kappa[w]) << w;
    EXPECT_EQ(back.last_contact.alpha_rad[w], m.last_contact.alpha_rad[w]) << w;
  }
}

TEST(Convert, MotionsDemandReachesTheAllocatorUnchanged) {
  MotionDemandOut d;
  d.fx_total_n = 1200.0;
  d.mz_nm = -350.0;
  d.vx_ref_m_s = 22.2;
  d.yaw_rate_ref_rad_s = 0.15;
  d.steer_rad = 0.02;
  const ev4wd_MotionDemand m = to_idl(d, 41, true);
  EXPECT_EQ(m.step, 41U);
  EXPECT_TRUE(m.finished);
  EXPECT_EQ(m.stamp_ns, 0) << "the stamp is the caller's";
  EXPECT_FALSE(to_idl(d, 40, false).finished);
  const MotionDemandOut back = to_demand(m);
  EXPECT_EQ(back.fx_total_n, 1200.0);
  EXPECT_EQ(back.mz_nm, -350.0);
  EXPECT_EQ(back.vx_ref_m_s, 22.2);
  EXPECT_EQ(back.yaw_rate_ref_rad_s, 0.15);
  EXPECT_EQ(back.steer_rad, 0.02);
}

TEST(Convert, ThePlantStepCarriesTheStepsContactAndEnergiesToTheRecorder) {
  VehicleStepResult p;
  for (std::size_t w = 0; w < kWheels; ++w) {
    p.contact.fz_n[w] = 4000.0 + static_cast<double>(w);
    p.contact.fx_n[w] = 100.0 * static_cast<double>(w + 1);
    p.contact.fy_n[w] = -10.0 * static_cast<double>(w + 1);
    p.contact.kappa[w] = 0.01 * static_cast<double>(w + 1);
    p.contact.alpha_rad[w] = -0.002 * static_cast<double>(w + 1);
  }
  p.e_drive_j = 11.0;
  p.e_slip_long_j = 0.5;
  p.e_slip_lat_j = 0.25;
  p.e_drag_j = 2.0;
  p.e_rolling_j = 1.0;
  const ev4wd_PlantStep ps = to_idl(p, 9, 5000.0, 4000.0);
  EXPECT_EQ(ps.step, 9U);
  EXPECT_EQ(ps.stamp_ns, 0) << "the stamp is the caller's";
  const PlantSample x = to_sample(ps);
  EXPECT_EQ(x.step, 9U);
  for (std::size_t w = 0; w < kWheels; ++w) {
    EXPECT_EQ(x.fz_n[w], p.contact.fz_n[w]) << w;
    EXPECT_EQ(x.fx_n[w], p.contact.fx_n[w]) << w;
    EXPECT_EQ(x.fy_n[w], p.contact.fy_n[w]) << w;
    EXPECT_EQ(x.slip_ratio[w], p.contact.kappa[w]) << w;
    EXPECT_EQ(x.slip_angle_rad[w], p.contact.alpha_rad[w]) << w;
  }
  EXPECT_EQ(x.e_drive_j, 11.0);
  EXPECT_EQ(x.e_slip_long_j, 0.5);
  EXPECT_EQ(x.e_slip_lat_j, 0.25);
  EXPECT_EQ(x.e_drag_j, 2.0);
  EXPECT_EQ(x.e_rolling_j, 1.0);
  EXPECT_EQ(x.kinetic_after_j, 5000.0);
  EXPECT_EQ(x.kinetic_start_j, 4000.0);
}

}  // namespace
}  // namespace ev4wd::svc

// The motion layer (control/motion.hpp): seed 000's vehicle dynamics controller (PI with feedforward on speed, P on
// yaw rate through the 2-DOF reference model) and the driver, as specs: a steady speed is held by the resistances'
// feedforward alone, a speed profile is tracked on a point mass, the reference model's steady-state gain is
// vx / (L + K vx^2) reached through its first-order lag, and every limit holds.
#include <gtest/gtest.h>

#include <cmath>

#include "control/motion.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

constexpr double kTs = 1e-3;

/// A straight-road maneuver at a speed profile (P yaw controller), optionally with a steering-wheel angle.
Maneuver profile(const PiecewiseLinear& speed, double steering_wheel_rad = 0.0) {
  Maneuver m;
  m.name = "test";
  m.duration_s = speed.xs().back();
  m.speed_m_s = speed;
  if (steering_wheel_rad != 0.0) {
    m.steering_wheel_rad = PiecewiseLinear({0.0, m.duration_s}, {steering_wheel_rad, steering_wheel_rad});
  }
  m.upper_controller = UpperController::kPYaw;
  return m;
}

/// Aerodynamic drag and rolling resistance at speed v (the controller's feedforward).
double resistances_n(const VehicleParams& p, double v) {
  return 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2 * v * std::abs(v) +
         p.rolling_coefficient * p.mass_kg * kGravity_m_s2 * smooth_sign(v, 0.05);
}

TEST(MotionController, HoldsASteadySpeedWithTheResistancesFeedforwardAlone) {
  const VehicleParams p = vehicle_a();
  const MotionController mc(p, profile(PiecewiseLinear({0.0, 100.0}, {20.0, 20.0})), MotionParams{});
  MotionState st;
  VehicleState s;
  s.vx_m_s = 20.0;
  for (int k = 0; k < 100; ++k) {
    const MotionDemandOut d = mc.step(st, kTs * k, s, kTs);
    ASSERT_NEAR(d.fx_total_n, resistances_n(p, 20.0), 1e-9) << "no error, no acceleration: only the resistances";
    ASSERT_EQ(d.mz_nm, 0.0) << "straight ahead";
  }
  EXPECT_EQ(st.speed_error_integral_m_s, 0.0);
}

TEST(MotionController, TracksASpeedProfileOnAPointMass) {
  // 0 -> 15 m/s in 10 s, held for 10 s; the vehicle a point mass m_eff dv/dt = Fx - resistances, starting 1 m/s slow.
  const VehicleParams p = vehicle_a();
  const MotionController mc(p, profile(PiecewiseLinear({0.0, 10.0, 20.0}, {0.0, 15.0, 15.0})), MotionParams{});
  MotionState st;
  VehicleState s;
  double worst_after_5s = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double t = kTs * k;
    const MotionDemandOut d = mc.step(st, t, s, kTs);
    s.vx_m_s += kTs * (d.fx_total_n - resistances_n(p, s.vx_m_s)) / p.effective_mass_kg();
    if (t > 5.0) {
      worst_after_5s = std::max(worst_after_5s, std::abs(d.vx_ref_m_s - s.vx_m_s));
    }
  }
  EXPECT_LT(worst_after_5s, 0.01) << "the feedforward of a_ref and the PI track the ramp and the hold";
  EXPECT_NEAR(s.vx_m_s, 15.0, 1e-3);
}

TEST(MotionController, ASpeedErrorGivesProportionalForceAndAnIntegralBoundedByItsLimit) {
  const VehicleParams p = vehicle_a();
  MotionParams mp;
  const MotionController mc(p, profile(PiecewiseLinear({0.0, 100.0}, {20.0, 20.0})), mp);
  MotionState st;
  VehicleState s;
  s.vx_m_s = 19.0;  // 1 m/s slow
  const MotionDemandOut first = mc.step(st, 0.0, s, kTs);
  const double m_eff = p.effective_mass_kg();
  EXPECT_NEAR(first.fx_total_n, resistances_n(p, 19.0) + m_eff * (mp.speed_kp_1_s + mp.speed_ki_1_s2 * kTs), 1e-6);
  for (int k = 1; k < 10000; ++k) {  // 10 s of a 1 m/s error would integrate to 10 m: held at the limit
    static_cast<void>(mc.step(st, kTs * k, s, kTs));
  }
  EXPECT_EQ(st.speed_error_integral_m_s, mp.speed_integral_limit_m_s);
}

TEST(MotionController, StandingStillWithAZeroReferenceDoesNotCreep) {
  const VehicleParams p = vehicle_a();
  const MotionController mc(p, profile(PiecewiseLinear({0.0, 10.0}, {0.0, 0.0})), MotionParams{});
  MotionState st;
  st.speed_error_integral_m_s = 1.5;
  const MotionDemandOut d = mc.step(st, 1.0, VehicleState{}, kTs);
  EXPECT_EQ(d.fx_total_n, 0.0) << "no rolling resistance pushed against at rest";
  EXPECT_EQ(st.speed_error_integral_m_s, 0.0);
}

TEST(ReferenceModel, SteadyStateGainIsTheBicycleModelsWithTheUndersteerGradient) {
  const VehicleParams p = vehicle_a();
  const ReferenceModel rm(p);
  const double l = p.wheelbase_m();
  const double k = p.mass_kg * (p.lr_m / rm.front_axle_stiffness_n_rad() - p.lf_m / rm.rear_axle_stiffness_n_rad()) / l;
  EXPECT_DOUBLE_EQ(rm.understeer_gradient_s2_m(), k);
  for (const double vx : {5.0, 15.0, 30.0}) {
    EXPECT_NEAR(rm.steady_state_yaw_rate(vx, 0.02), vx * 0.02 / (l + k * vx * vx), 1e-15);
    // Against the kinematic yaw rate vx delta / L: smaller by (L + K vx^2) / L (understeer K > 0, oversteer K < 0).
    EXPECT_NEAR((vx * 0.02 / l) / rm.steady_state_yaw_rate(vx, 0.02), 1.0 + k * vx * vx / l, 1e-12);
  }
  // At walking pace the gain is the kinematic one, vx / L.
  EXPECT_NEAR(rm.steady_state_yaw_rate(0.5, 0.02) / (0.5 * 0.02 / l), 1.0, 1e-3);
  EXPECT_EQ(rm.steady_state_yaw_rate(20.0, 0.0), 0.0);
}

TEST(MotionController, YawRateReferenceReachesTheSteadyStateGainThroughItsLag) {
  const VehicleParams p = vehicle_a();
  MotionParams mp;
  const double steer_wheel = 0.32;  // 0.02 rad at the road wheels
  const MotionController mc(p, profile(PiecewiseLinear({0.0, 10.0}, {20.0, 20.0}), steer_wheel), mp);
  const ReferenceModel rm(p);
  const double r_ss = rm.steady_state_yaw_rate(20.0, steer_wheel / p.steering_ratio);
  MotionState st;
  VehicleState s;
  s.vx_m_s = 20.0;
  const MotionDemandOut first = mc.step(st, 0.0, s, kTs);
  EXPECT_NEAR(first.steer_rad, steer_wheel / p.steering_ratio, 1e-15);
  EXPECT_NEAR(first.yaw_rate_ref_rad_s, kTs / (mp.yaw_rate_ref_time_constant_s + kTs) * r_ss, 1e-15)
      << "one step of the first-order lag";
  MotionDemandOut d = first;
  for (int k = 1; k < 2000; ++k) {  // 40 time constants
    s.yaw_rate_rad_s = d.yaw_rate_ref_rad_s;
    d = mc.step(st, kTs * k, s, kTs);
  }
  EXPECT_NEAR(d.yaw_rate_ref_rad_s, r_ss, 1e-9 * std::abs(r_ss));
  EXPECT_NEAR(d.mz_nm, 0.0, 1e-3) << "the reference reached and tracked: no moment left";
  // Tracking error: Mz = Iz kp e_r once the reference is steady.
  s.yaw_rate_rad_s = d.yaw_rate_ref_rad_s - 0.01;
  const MotionDemandOut e = mc.step(st, 1.0, s, kTs);
  EXPECT_NEAR(e.mz_nm, p.iz_kg_m2 * mp.yaw_kp_1_s * 0.01, 1e-3);
}

TEST(MotionController, SteeringIsClampedToTheRoadWheelLimitAndYawControlCanBeOff) {
  const VehicleParams p = vehicle_a();
  MotionParams mp;
  mp.yaw_control = false;
  const MotionController mc(p, profile(PiecewiseLinear({0.0, 10.0}, {20.0, 20.0}), 50.0), mp);
  MotionState st;
  VehicleState s;
  s.vx_m_s = 20.0;
  const MotionDemandOut d = mc.step(st, 0.0, s, kTs);
  EXPECT_EQ(d.steer_rad, mp.max_road_wheel_rad);
  EXPECT_EQ(d.steering_wheel_rad, mp.max_road_wheel_rad * p.steering_ratio);
  EXPECT_EQ(d.mz_nm, 0.0);
  EXPECT_NE(d.yaw_rate_ref_rad_s, 0.0) << "the reference is still computed";
  EXPECT_EQ(mc.driver_steer_rad(0.0, s), mp.max_road_wheel_rad);
}

TEST(MotionController, TheManeuversUpperControllerIsTheDefaultAndParamsOverrideIt) {
  const VehicleParams p = vehicle_a();
  Maneuver m = profile(PiecewiseLinear({0.0, 10.0}, {20.0, 20.0}));
  m.upper_controller = UpperController::kLqrDyc;
  EXPECT_EQ(MotionController(p, m, MotionParams{}).upper_controller(), UpperController::kLqrDyc);
  MotionParams mp;
  mp.upper_controller = UpperController::kPYaw;
  EXPECT_EQ(MotionController(p, m, mp).upper_controller(), UpperController::kPYaw);
}

}  // namespace
}  // namespace ev4wd

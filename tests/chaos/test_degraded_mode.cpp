// The allocator's degraded mode (docs/faults.md): with wheels lost, the demand the others cannot meet is cut by the
// configured policy (the yaw moment first by default: Mz is tracked when Fx cannot be); a stuck drive is allocated
// as a known disturbance (its force and moment subtracted, the others give the rest), not as zero; motion's
// reference governor takes the unallocated force off its next demand instead of integrating the error; the wheel
// faults' signal encoding and what a faulty inverter does with a command.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "alloc/strategy.hpp"
#include "allocation_input.hpp"
#include "control/motion.hpp"
#include "control/wheel_fault.hpp"
#include "effectiveness/demand_cut.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd {
namespace {

AllocationInput input(const VehicleParams& v, double fx_n, double mz_nm) {
  return testing::drive_limited_input(v, fx_n, mz_nm);
}

/// Seed 000 eq. 7: the total force and yaw moment of four wheel torques.
struct Achieved {
  double fx_n;
  double mz_nm;
};
Achieved achieved(const VehicleParams& v, const PerWheel<double>& t) {
  const double left = t[0] + t[2];
  const double right = t[1] + t[3];
  return {(left + right) / v.wheel_radius_m, v.track_m / (2.0 * v.wheel_radius_m) * (right - left)};
}

const char* const kDriveLimited[] = {"even", "static-qp", "mpc-motor"};

AllocationOutput settle(AllocationStrategy& s, const AllocationInput& in) {
  AllocationOutput out;
  for (int k = 0; k < 40; ++k) {  // the MPC's rate terms settle
    out = s.allocate(in);
  }
  return out;
}

// fl and rl lost (the case): the right side alone cannot give a large Fx and a yaw moment together.
TEST(DegradedMode, TheYawMomentIsTrackedWhenTheForceCannotBe) {
  const VehicleParams v = vehicle_a();
  for (const char* name : kDriveLimited) {
    SCOPED_TRACE(name);
    auto s = make_strategy(name, StrategyContext{v, 1e-3});
    AllocationInput in = input(v, 2000.0, 300.0);
    in.wheels[0].alive = false;
    in.wheels[2].alive = false;
    const AllocationOutput out = settle(*s, in);
    const Achieved a = achieved(v, out.torque_planned_nm);
    EXPECT_NE(out.status & alloc_status::kSaturated, 0U);
    EXPECT_NEAR(a.mz_nm, 300.0, 6.0) << "the moment is kept";
    EXPECT_NEAR(out.mz_unallocated_nm, 0.0, 6.0);
    EXPECT_GT(out.fx_unallocated_n, 500.0) << "the force gives way";
    EXPECT_NEAR(a.fx_n + out.fx_unallocated_n, 2000.0, 20.0) << "unallocated is reported against the demand";
  }
}

TEST(DegradedMode, FxFirstKeepsTheForceAndGivesUpTheMoment) {
  const VehicleParams v = vehicle_a();
  auto s = make_strategy("static-qp", StrategyContext{v, 1e-3});
  s->set_degraded_policy(DegradedPolicy::kFxFirst);
  AllocationInput in = input(v, 2000.0, 300.0);
  in.wheels[0].alive = false;
  in.wheels[2].alive = false;
  const AllocationOutput out = settle(*s, in);
  const Achieved a = achieved(v, out.torque_planned_nm);
  // Right side only: the most force is both right wheels at their limits, which is also a yaw moment k (T_fr+T_rr).
  const double t_max = in.wheels[1].limits.max_nm + in.wheels[3].limits.max_nm;
  EXPECT_NEAR(a.fx_n, t_max / v.wheel_radius_m, 2.0);
  EXPECT_NEAR(a.mz_nm, v.track_m / (2.0 * v.wheel_radius_m) * t_max, 2.0);
  EXPECT_NE(out.status & alloc_status::kSaturated, 0U);
}

TEST(DegradedMode, ProportionalKeepsTheDemandsDirection) {
  const VehicleParams v = vehicle_a();
  PerWheel<TorqueLimits> lim{};
  const AllocationInput in = input(v, 0.0, 0.0);
  for (std::size_t j = 0; j < kWheels; ++j) {
    lim[j] = in.wheels[j].limits;
  }
  const PerWheel<bool> alive{false, true, true, true};
  const AttainableDemand p =
      attainable_demand(v.wheel_radius_m, v.track_m, 4000.0, -900.0, lim, alive, DegradedPolicy::kProportional);
  EXPECT_TRUE(p.saturated);
  EXPECT_LT(p.fx_n, 4000.0);
  EXPECT_NEAR(p.mz_nm / p.fx_n, -900.0 / 4000.0, 1e-12);
  // Inside the set every policy gives the demand back bit for bit.
  for (const DegradedPolicy pol : {DegradedPolicy::kMzFirst, DegradedPolicy::kFxFirst, DegradedPolicy::kProportional}) {
    const AttainableDemand d = attainable_demand(v.wheel_radius_m, v.track_m, 123.456, -78.9, lim, alive, pol);
    EXPECT_FALSE(d.saturated);
    EXPECT_EQ(d.fx_n, 123.456);
    EXPECT_EQ(d.mz_nm, -78.9);
  }
  EXPECT_EQ(parse_degraded_policy("fx-first"), DegradedPolicy::kFxFirst);
  EXPECT_THROW(static_cast<void>(parse_degraded_policy("yaw-first")), std::invalid_argument);
}

// A drive stuck at 80 N m on fl: the others give the rest of the demand, so the four together give the demand
// (eq. 7); allocated as zero, the vehicle would get 80 N m more than asked on the left (and a yaw moment).
TEST(DegradedMode, AStuckTorqueIsAllocatedAsAKnownDisturbance) {
  const VehicleParams v = vehicle_a();
  for (const char* name : kDriveLimited) {
    SCOPED_TRACE(name);
    auto s = make_strategy(name, StrategyContext{v, 1e-3});
    AllocationInput in = input(v, 600.0, 150.0);
    in.wheels[0].torque_fixed = true;
    in.wheels[0].torque_nm = 80.0;
    const AllocationOutput out = settle(*s, in);
    EXPECT_EQ(out.torque_planned_nm[0], 80.0);
    const Achieved a = achieved(v, out.torque_planned_nm);
    EXPECT_NEAR(a.fx_n, 600.0, 3.0);
    EXPECT_NEAR(a.mz_nm, 150.0, 3.0);
    EXPECT_NEAR(out.fx_unallocated_n, 0.0, 3.0);
    // As zero (the wheel merely lost), the others would be asked for all of it: 80 N m of fl more in reality.
    AllocationInput as_lost = in;
    as_lost.wheels[0].torque_fixed = false;
    as_lost.wheels[0].alive = false;
    auto s2 = make_strategy(name, StrategyContext{v, 1e-3});
    const AllocationOutput wrong = settle(*s2, as_lost);
    PerWheel<double> real = wrong.torque_planned_nm;
    real[0] = 80.0;  // what the stuck drive gives anyway
    EXPECT_GT(std::abs(achieved(v, real).fx_n - 600.0), 200.0);
  }
}

TEST(DegradedMode, WithNoFaultTheGuardIsUnchangedBitForBit) {
  const VehicleParams v = vehicle_a();
  auto a = make_strategy("static-qp", StrategyContext{v, 1e-3});
  auto b = make_strategy("static-qp", StrategyContext{v, 1e-3});
  b->set_degraded_policy(DegradedPolicy::kMzFirst);
  for (double fx : {100.0, 900.0, 5000.0}) {
    const AllocationOutput x = a->allocate(input(v, fx, 200.0));
    const AllocationOutput y = b->allocate(input(v, fx, 200.0));
    for (std::size_t j = 0; j < kWheels; ++j) {
      EXPECT_EQ(x.torque_planned_nm[j], y.torque_planned_nm[j]);
    }
    EXPECT_EQ(x.fx_unallocated_n, y.fx_unallocated_n);
  }
}

// The reference governor: told that u of its last demand could not be given, the speed controller asks u less
// (delta += u / (m_eff kp)) and holds its integrator; with nothing said it is the plain controller, bit for bit.
TEST(ReferenceGovernor, TakesTheUnallocatedForceOffTheNextDemandAndHoldsTheIntegrator) {
  const VehicleParams v = vehicle_a();
  const Maneuver m = load_maneuver("accel-lanechange-decel");
  const MotionController c(v, m, MotionParams{});
  VehicleState s{};
  s.vx_m_s = 10.0;
  MotionState plain{};
  MotionState told{};
  MotionState quiet{};
  const MotionDemandOut d0 = c.step(plain, 3.0, s, 1e-3);
  const MotionDemandOut q0 = c.step(quiet, 3.0, s, 1e-3, AllocationFeedback{});
  EXPECT_EQ(d0.fx_total_n, q0.fx_total_n);
  EXPECT_EQ(plain.speed_error_integral_m_s, quiet.speed_error_integral_m_s);
  // Within the governor's rate (m_eff kp governor_max_rate ts per step), u is taken off at once.
  const MotionParams mp{};
  const double u = 0.5 * v.effective_mass_kg() * mp.speed_kp_1_s * mp.governor_max_rate_m_s2 * 1e-3;
  const MotionDemandOut t0 = c.step(told, 3.0, s, 1e-3, AllocationFeedback{true, u});
  // u less, and the integral term the plain controller added this step (m_eff ki e_v ts) not added
  const double integral_term = v.effective_mass_kg() * MotionParams{}.speed_ki_1_s2 * plain.speed_error_integral_m_s;
  EXPECT_NEAR(d0.fx_total_n - t0.fx_total_n, u + integral_term, 1e-6);
  EXPECT_EQ(told.speed_error_integral_m_s, 0.0) << "no wind-up on an error the wheels cannot close";
  EXPECT_LT(t0.vx_ref_governed_m_s, t0.vx_ref_m_s);
  EXPECT_EQ(t0.vx_ref_m_s, d0.vx_ref_m_s) << "the profile's reference is still reported as such";
  // Once the allocator gives everything again, the offset returns at governor_recovery_m_s2, not at once.
  const double offset = told.speed_ref_offset_m_s;
  static_cast<void>(c.step(told, 3.001, s, 1e-3, AllocationFeedback{}));
  EXPECT_NEAR(told.speed_ref_offset_m_s, offset - MotionParams{}.governor_recovery_m_s2 * 1e-3, 1e-12);
}

// A burst of shortfall (seven ticks of 670 N: the wheel states of two live wheels late on a loaded machine, as
// measured in a wheel-kill run) lowers the reference at the governor's rate only: the next demand loses about
// 80 N (m_eff kp r ts per tick, m_eff 1155 kg), not the 4700 N the burst summed to (which stopped the
// acceleration for 0.4 s).
TEST(ReferenceGovernor, ABurstOfLateTicksMovesTheReferenceAtItsRateOnly) {
  const VehicleParams v = vehicle_a();
  const MotionController c(v, load_maneuver("accel-lanechange-decel"), MotionParams{});
  VehicleState s{};
  s.vx_m_s = 10.0;
  MotionState plain{};
  MotionState told{};
  MotionDemandOut d;
  MotionDemandOut t;
  for (int k = 0; k < 7; ++k) {
    d = c.step(plain, 3.0, s, 1e-3);
    t = c.step(told, 3.0, s, 1e-3, AllocationFeedback{true, 670.0});
  }
  const MotionParams mp{};
  EXPECT_NEAR(told.speed_ref_offset_m_s, 7 * mp.governor_max_rate_m_s2 * 1e-3, 1e-12);
  const double integral_terms = v.effective_mass_kg() * mp.speed_ki_1_s2 * plain.speed_error_integral_m_s;
  EXPECT_LT(d.fx_total_n - t.fx_total_n, 150.0 + integral_terms);
  EXPECT_GT(t.fx_total_n, 0.5 * d.fx_total_n) << "the vehicle keeps accelerating";
}

// Statuses that keep saying "saturated" (a stall: late, in bursts) cannot push the reference past the vehicle.
TEST(ReferenceGovernor, TheGovernedReferenceStaysWithinOneMetrePerSecondOfTheVehicle) {
  const VehicleParams v = vehicle_a();
  const MotionController c(v, load_maneuver("accel-lanechange-decel"), MotionParams{});
  VehicleState s{};
  s.vx_m_s = 10.0;
  MotionState st{};
  MotionDemandOut d;
  for (int k = 0; k < 1000; ++k) {  // 1 s: longer than the governor's rate needs to reach the bound
    d = c.step(st, 3.0, s, 1e-3, AllocationFeedback{true, 5000.0});
  }
  EXPECT_NEAR(st.speed_ref_offset_m_s, std::max(0.0, d.vx_ref_m_s - s.vx_m_s) + 1.0, 1e-12);
  EXPECT_NEAR(d.vx_ref_governed_m_s, s.vx_m_s - 1.0, 1e-9);
}

TEST(WheelFault, SignalValueRoundTripsAndTheInverterObeysItsFailureMode) {
  for (const WheelFaultKind k : {WheelFaultKind::kTorqueLost, WheelFaultKind::kTorqueStuck, WheelFaultKind::kDerated}) {
    const WheelFault f{k, 0.37, 0b0100U};
    const WheelFault g = decode_wheel_fault(encode_wheel_fault(f));
    EXPECT_EQ(g.kind, k);
    EXPECT_EQ(g.wheel_mask, 0b0100U);
    EXPECT_DOUBLE_EQ(g.fraction, 0.37);
  }
  EXPECT_EQ(decode_wheel_fault(0).kind, WheelFaultKind::kNone);
  EXPECT_EQ(decode_wheel_fault(0).fraction, 1.0) << "no fault: the full limits (and no change seen by the wheel)";
  const TorqueLimits lim{200.0, -150.0};
  const WheelCommandIn cmd{WheelMode::kTorque, 180.0, 0.0, 0.0};
  EXPECT_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kTorqueLost, 1.0, 1U}, cmd, 50.0, 60.0, lim).torque_nm, 0.0);
  EXPECT_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kTorqueStuck, 1.0, 1U}, cmd, 50.0, 60.0, lim).torque_nm, 50.0);
  EXPECT_DOUBLE_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kDerated, 0.5, 1U}, cmd, 50.0, 60.0, lim).torque_nm,
                   100.0);
  const WheelCommandIn braking{WheelMode::kTorque, -140.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kDerated, 0.5, 1U}, braking, 0.0, 0.0, lim).torque_nm,
                   -75.0);
  const std::uint32_t h = wheel_fault_health(WheelFault{WheelFaultKind::kDerated, 0.4, 1U});
  EXPECT_NE(h & wheel_health::kDerated, 0U);
  EXPECT_DOUBLE_EQ(derate_fraction(h), 0.4);
  EXPECT_EQ(derate_fraction(0), 1.0);
}

}  // namespace
}  // namespace ev4wd

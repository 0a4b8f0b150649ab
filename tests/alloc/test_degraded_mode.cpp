// The allocator's degraded mode (docs/faults.md), in the shared guard every strategy has: with wheels lost, the
// demand the others cannot meet is cut by the configured policy (the yaw moment first by default: Mz is tracked when
// Fx cannot be); a stuck drive is allocated as a known disturbance (its force and moment subtracted, the others give
// the rest), not as zero.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "alloc/strategy.hpp"
#include "allocation_input.hpp"
#include "effectiveness/demand_cut.hpp"
#include "params/presets.hpp"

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

}  // namespace
}  // namespace ev4wd

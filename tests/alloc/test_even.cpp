// The `even` strategy and the effectiveness model (seed 000 eq. 7).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "alloc/pseudo_inverse.hpp"
#include "alloc/strategy.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

AllocationInput demand(double fx_n, double mz_nm, double limit_nm = 100.0) {
  AllocationInput in;
  in.fx_demand_n = fx_n;
  in.mz_demand_nm = mz_nm;
  in.vx_m_s = 10.0;
  for (auto& w : in.wheels) {
    w.limits = TorqueLimits{limit_nm, -limit_nm};
    w.omega_rad_s = 10.0 / 0.298;
  }
  return in;
}

TEST(Even, EqualSplitPlusLeftRightDifferenceForTheYawMoment) {
  auto s = make_strategy("even", StrategyContext{vehicle_a(), 1e-3});
  const AllocationOutput out = s->allocate(demand(800.0, 300.0));
  const double r = 0.298;
  const double d = 1.48;
  // T_left = R Fx / 4 - R Mz / (2 d), T_right = R Fx / 4 + R Mz / (2 d)
  EXPECT_NEAR(out.torque_planned_nm[0], r * 800.0 / 4 - r * 300.0 / (2 * d), 1e-9);
  EXPECT_NEAR(out.torque_planned_nm[1], r * 800.0 / 4 + r * 300.0 / (2 * d), 1e-9);
  EXPECT_NEAR(out.torque_planned_nm[2], out.torque_planned_nm[0], 1e-9);
  EXPECT_NEAR(out.torque_planned_nm[3], out.torque_planned_nm[1], 1e-9);
  EXPECT_NEAR(out.fx_unallocated_n, 0.0, 1e-9);
  EXPECT_NEAR(out.mz_unallocated_nm, 0.0, 1e-9);
  EXPECT_EQ(out.status, alloc_status::kOk);
  for (const auto& c : out.commands) {
    EXPECT_EQ(c.mode, WheelMode::kTorque);
  }
}

TEST(Even, ReportsTheUnallocatedForceWhenLimitsBind) {
  auto s = make_strategy("even", StrategyContext{vehicle_a(), 1e-3});
  const AllocationOutput out = s->allocate(demand(2000.0, 0.0, 50.0));
  for (double t : out.torque_planned_nm) {
    EXPECT_NEAR(t, 50.0, 1e-9);
  }
  EXPECT_NEAR(out.fx_unallocated_n, 2000.0 - 4 * 50.0 / 0.298, 1e-6);
  EXPECT_TRUE(out.status & alloc_status::kSaturated);
}

TEST(Even, ReallocatesOverTheWheelsThatAreAlive) {
  auto s = make_strategy("even", StrategyContext{vehicle_a(), 1e-3});
  AllocationInput in = demand(600.0, 0.0);
  in.wheels[1].alive = false;  // front right lost
  const AllocationOutput out = s->allocate(in);
  EXPECT_EQ(out.commands[1].mode, WheelMode::kSafe);
  EXPECT_EQ(out.torque_planned_nm[1], 0.0);
  const WheelEffectiveness eff(0.298, 1.48);
  const Eigen::Vector2d achieved = eff.apply(out.torque_planned_nm);
  EXPECT_NEAR(achieved(0), 600.0, 1e-6);
  EXPECT_NEAR(achieved(1), 0.0, 1e-6);
}

TEST(Even, NonFiniteInputIsRejectedAndTheLastCommandHeld) {
  auto s = make_strategy("even", StrategyContext{vehicle_a(), 1e-3});
  const AllocationOutput good = s->allocate(demand(400.0, 0.0));
  const AllocationOutput bad = s->allocate(demand(std::numeric_limits<double>::quiet_NaN(), 0.0));
  EXPECT_TRUE(bad.status & alloc_status::kInputRejected);
  for (std::size_t w = 0; w < kWheels; ++w) {
    EXPECT_EQ(bad.torque_planned_nm[w], good.torque_planned_nm[w]);
    EXPECT_TRUE(std::isfinite(bad.commands[w].torque_nm));
  }
}

/// A strategy whose computation goes wrong on demand: the shared guard must never pass a NaN on.
class FaultyStrategy final : public AllocationStrategy {
 public:
  FaultyStrategy() : AllocationStrategy(VehicleParams{}) { reset(); }
  [[nodiscard]] std::string_view name() const override { return "faulty"; }
  bool emit_nan = false;

 protected:
  void on_reset() override {}
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override {
    AllocationOutput out;
    for (std::size_t w = 0; w < kWheels; ++w) {
      out.commands[w] = WheelCommandIn{WheelMode::kTorque, emit_nan ? std::nan("") : in.fx_demand_n, 0.0, 0.0};
      out.torque_planned_nm[w] = out.commands[w].torque_nm;
    }
    return out;
  }
};

TEST(Strategies, TheSharedGuardHoldsTheLastGoodOutputInsteadOfANan) {
  FaultyStrategy s;
  const AllocationOutput first = s.allocate(demand(0.0, 0.0));  // before any good output: zero torque
  EXPECT_EQ(first.commands[0].torque_nm, 0.0);
  EXPECT_EQ(s.allocate(demand(7.0, 0.0)).commands[0].torque_nm, 7.0);
  s.emit_nan = true;
  const AllocationOutput held = s.allocate(demand(9.0, 0.0));
  EXPECT_EQ(held.commands[0].torque_nm, 7.0);
  EXPECT_TRUE(held.status & alloc_status::kFallback);
  s.reset();
  s.emit_nan = false;
  const AllocationOutput rejected = s.allocate(demand(std::numeric_limits<double>::infinity(), 0.0));
  EXPECT_TRUE(rejected.status & alloc_status::kInputRejected);
  EXPECT_EQ(rejected.commands[0].mode, WheelMode::kTorque);
  EXPECT_EQ(rejected.commands[0].torque_nm, 0.0);
}

TEST(Strategies, UnknownNameIsRefusedAtSetup) {
  EXPECT_THROW((void)make_strategy("nope", StrategyContext{vehicle_a(), 1e-3}), std::invalid_argument);
}

}  // namespace
}  // namespace ev4wd

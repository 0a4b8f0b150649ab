// The tick's wheel set in the allocation input (apply_wheel_set): alive as chosen, limits times the rejoin ramp;
// in real time a derated wheel's limits cut to its fraction and a stuck wheel alive with its torque fixed, both
// degrading the allocation; lockstep ignores what the states report. What the allocator saw at a tick (sight).
#include "allocator/wheel_inputs.hpp"

#include <gtest/gtest.h>

#include "control/wheel_unit.hpp"

namespace ev4wd::svc {
namespace {

constexpr std::int64_t kMs = 1'000'000;

AllocationInput input_with_limits(double max_nm) {
  AllocationInput in;
  for (auto& f : in.wheels) {
    f.limits.max_nm = max_nm;
    f.limits.min_nm = -max_nm;
    f.alive = true;
  }
  return in;
}

PerWheel<ev4wd_WheelState> states_with_health(PerWheel<std::uint32_t> health) {
  PerWheel<ev4wd_WheelState> s{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    s[w].health = health[w];
  }
  return s;
}

constexpr std::uint32_t kDerated40 = wheel_health::kDerated | (40U << wheel_health::kDeratePercentShift);
constexpr PerWheel<double> kNoRamp{1.0, 1.0, 1.0, 1.0};

TEST(WheelInputs, TheChosenWheelsAreAliveWithTheirLimitsTimesTheRamp) {
  AllocationInput in = input_with_limits(200.0);
  const bool degraded =
      apply_wheel_set(in, 0xBU, 0U, PerWheel<double>{1.0, 0.25, 1.0, 1.0}, states_with_health({}), true);
  EXPECT_FALSE(degraded) << "a lost wheel is not a degraded drive (the shell flags the smaller set)";
  EXPECT_TRUE(in.wheels[0].alive);
  EXPECT_TRUE(in.wheels[1].alive);
  EXPECT_FALSE(in.wheels[2].alive);
  EXPECT_EQ(in.wheels[1].limits.max_nm, 50.0) << "a rejoining wheel's share ramps up";
  EXPECT_EQ(in.wheels[1].limits.min_nm, -50.0);
  EXPECT_EQ(in.wheels[3].limits.max_nm, 200.0);
}

TEST(WheelInputs, RealTimeCutsADeratedWheelAndTakesAStuckOneAsAKnownDisturbance) {
  AllocationInput in = input_with_limits(200.0);
  const bool degraded = apply_wheel_set(in, 0xBU, 0x4U, kNoRamp, states_with_health({0, kDerated40, 0, 0}), true);
  EXPECT_TRUE(degraded);
  EXPECT_DOUBLE_EQ(in.wheels[1].limits.max_nm, 80.0);
  EXPECT_DOUBLE_EQ(in.wheels[1].limits.min_nm, -80.0);
  EXPECT_TRUE(in.wheels[2].alive) << "stuck: alive, its torque a known disturbance";
  EXPECT_TRUE(in.wheels[2].torque_fixed);
  EXPECT_FALSE(in.wheels[0].torque_fixed);
}

TEST(WheelInputs, LockstepIgnoresWhatTheStatesReport) {
  AllocationInput in = input_with_limits(200.0);
  EXPECT_FALSE(apply_wheel_set(in, 0xFU, 0x4U, kNoRamp, states_with_health({kDerated40, 0, 0, 0}), false));
  EXPECT_EQ(in.wheels[0].limits.max_nm, 200.0);
  EXPECT_FALSE(in.wheels[2].torque_fixed);
}

TEST(WheelInputs, TheSightingIsTheTicksLivelinessFreshnessStallAndStates) {
  rt::OwnStallTracker stall;
  const std::int64_t epoch = 1000 * kMs;
  for (std::uint64_t k = 0; k < 100; ++k) {
    stall.tick(k, epoch + static_cast<std::int64_t>(k) * kMs, epoch + static_cast<std::int64_t>(k) * kMs);
  }
  const std::int64_t now = epoch + 100 * kMs;
  AllocatorInputs inputs;
  ev4wd_WheelState s{};
  s.wheel = 0;
  s.step = 100;
  s.health = wheel_health::kTorqueStuck;
  inputs.offer(s, 0, true, now - 2 * kMs);  // fresh
  s.wheel = 2;
  s.step = 90;
  s.health = 0;
  inputs.offer(s, 0, true, now - 8 * kMs);  // older than 5 periods
  const WheelSighting seen = sight(100, now, 0xDU, stall, inputs, kMs);
  EXPECT_EQ(seen.k, 100U);
  EXPECT_EQ(seen.now_ns, now);
  EXPECT_EQ(seen.seen_live, 0xDU);
  EXPECT_EQ(seen.seen_fresh, 0x1U);
  EXPECT_EQ(seen.fresh, 0x1U) << "no stall: running time is wall time";
  EXPECT_FALSE(seen.recovering);
  EXPECT_EQ(seen.state_step[0], 100U);
  EXPECT_EQ(seen.state_step[2], 90U);
  EXPECT_EQ(seen.state_health[0], wheel_health::kTorqueStuck);
}

}  // namespace
}  // namespace ev4wd::svc

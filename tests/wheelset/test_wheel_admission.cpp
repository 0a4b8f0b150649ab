// The rejoin rule of a wheel that dropped out of the allocation (WheelAdmission), driven tick by tick.
#include <gtest/gtest.h>

#include <cstdint>

#include "wheelset/wheel_admission.hpp"

namespace ev4wd {
namespace {

constexpr std::uint32_t kAll = 0xFU;
constexpr std::uint32_t kFl = 1U << 0;
constexpr std::uint32_t kOthers = kAll & ~kFl;

/// Drives the admission with the wheels' latest states: every tick may carry a new state of wheel fl.
struct Driver {
  WheelAdmission a;
  std::uint64_t k = 0;
  PerWheel<std::uint64_t> step{};
  PerWheel<std::uint32_t> health{};

  /// One tick; `new_state`: wheel fl sent a new state (its health `fl_health`) since the last tick.
  std::uint32_t tick(std::uint32_t usable, std::uint32_t live, bool new_state = true, std::uint32_t fl_health = 0) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      step[w] = (w == 0 && !new_state) ? step[w] : k + 1;
    }
    health[0] = fl_health;
    const std::uint32_t m = a.admit(k, usable, live, 0, step, health);
    ++k;
    return m;
  }

  /// Wheel fl's liveliness lost for one tick, then kRejoinStates - 1 healthy states (one short of readmission).
  void lose_and_almost_rejoin() {
    tick(kAll, kAll);
    tick(kOthers, kOthers);
    for (int n = 1; n < WheelAdmission::kRejoinStates; ++n) {
      EXPECT_EQ(tick(kAll, kAll), kOthers) << "after " << n << " healthy states";
    }
  }
};

TEST(WheelAdmission, EveryWheelIsAdmittedAtTheStart) {
  Driver d;
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
  for (const double r : d.a.ramp()) {
    EXPECT_EQ(r, 1.0);
  }
}

TEST(WheelAdmission, AWheelThatWasStaleForAFewTicksIsBackAtOnceWithoutRamp) {
  Driver d;
  d.tick(kAll, kAll);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(d.tick(kOthers, kAll), kOthers);  // stale, but its liveliness held
  }
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
  EXPECT_EQ(d.a.readmitted(), 0U);
  EXPECT_EQ(d.a.ramp()[0], 1.0);
}

TEST(WheelAdmission, AWheelWhoseLivelinessWasLostNeedsRejoinStatesDistinctHealthyStates) {
  Driver d;
  d.lose_and_almost_rejoin();
  EXPECT_EQ(d.tick(kAll, kAll), kAll);  // the kRejoinStates-th
  EXPECT_EQ(d.a.readmitted(), kFl);
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
  EXPECT_EQ(d.a.readmitted(), 0U);  // said once
}

TEST(WheelAdmission, AnUnhealthyStateResetsTheCount) {
  Driver d;
  d.lose_and_almost_rejoin();
  EXPECT_EQ(d.tick(kAll, kAll, true, wheel_health::kCommandStale), kOthers);  // would have been the last
  for (int n = 1; n < WheelAdmission::kRejoinStates; ++n) {
    EXPECT_EQ(d.tick(kAll, kAll), kOthers);
  }
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
}

TEST(WheelAdmission, EveryUnhealthyBitResetsTheCountAndALimitFlagDoesNot) {
  for (const std::uint32_t bit : {wheel_health::kCommandStale, wheel_health::kCommandRejected,
                                  wheel_health::kOverCurrent, wheel_health::kTorqueLost, wheel_health::kTorqueStuck}) {
    Driver d;
    d.lose_and_almost_rejoin();
    EXPECT_EQ(d.tick(kAll, kAll, true, bit), kOthers) << "health bit " << bit;
  }
  Driver d;
  d.lose_and_almost_rejoin();
  EXPECT_EQ(d.tick(kAll, kAll, true, wheel_health::kTorqueLimited | wheel_health::kVoltageLimited), kAll);
}

TEST(WheelAdmission, ATickWithoutANewStateNeitherCountsNorResets) {
  Driver d;
  d.tick(kAll, kAll);
  d.tick(kOthers, kOthers);
  for (int n = 1; n < WheelAdmission::kRejoinStates; ++n) {
    EXPECT_EQ(d.tick(kAll, kAll), kOthers);
    // no new state (the health given is not a state's): neither counted nor a reset
    EXPECT_EQ(d.tick(kAll, kAll, false, wheel_health::kCommandStale), kOthers);
    EXPECT_EQ(d.tick(kAll, kAll, false), kOthers);
  }
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
}

TEST(WheelAdmission, AWheelThatTurnsUnusableWhileRejoiningStartsItsCountAgain) {
  Driver d;
  d.lose_and_almost_rejoin();
  EXPECT_EQ(d.tick(kOthers, kAll), kOthers);  // stale once: the count is lost, the rejoin rule still applies
  for (int n = 1; n < WheelAdmission::kRejoinStates; ++n) {
    EXPECT_EQ(d.tick(kAll, kAll), kOthers);
  }
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
}

TEST(WheelAdmission, AWheelThatReportedADriveFaultMustPassTheRejoinRule) {
  WheelAdmission a;
  PerWheel<std::uint64_t> step{};
  const PerWheel<std::uint32_t> health{};
  a.admit(0, kAll, kAll, 0, step, health);
  EXPECT_EQ(a.admit(1, kOthers, kAll, kFl, step, health), kOthers);  // torque lost: not usable, faulted, alive
  EXPECT_EQ(a.rejoining(), kFl);
  for (int n = 0; n < WheelAdmission::kRejoinStates; ++n) {
    step[0] = 10 + static_cast<std::uint64_t>(n);
    const std::uint32_t m = a.admit(2 + static_cast<std::uint64_t>(n), kAll, kAll, 0, step, health);
    EXPECT_EQ(m, n + 1 < WheelAdmission::kRejoinStates ? kOthers : kAll) << "state " << n + 1;
  }
  EXPECT_EQ(a.rejoining(), 0U);
}

TEST(WheelAdmission, TheRampGrowsLinearlyToOneOverRejoinRampTicks) {
  Driver d;
  d.lose_and_almost_rejoin();
  const auto ramp_ticks = static_cast<double>(WheelAdmission::kRejoinRampTicks);
  for (std::uint64_t i = 1; i < WheelAdmission::kRejoinRampTicks; ++i) {  // the first is the readmission's tick
    EXPECT_EQ(d.tick(kAll, kAll), kAll);
    EXPECT_DOUBLE_EQ(d.a.ramp()[0], static_cast<double>(i) / ramp_ticks) << "tick " << i << " of the ramp";
    EXPECT_EQ(d.a.ramp()[1], 1.0);  // the others are not ramped
  }
  d.tick(kAll, kAll);
  EXPECT_EQ(d.a.ramp()[0], 1.0);
  d.tick(kAll, kAll);
  EXPECT_EQ(d.a.ramp()[0], 1.0);
}

TEST(WheelAdmission, AWheelLostDuringItsRampRampsAgainFromTheStartWhenReadmitted) {
  Driver d;
  d.lose_and_almost_rejoin();
  for (int n = 0; n < 10; ++n) {
    d.tick(kAll, kAll);
  }
  EXPECT_DOUBLE_EQ(d.a.ramp()[0], 10.0 / static_cast<double>(WheelAdmission::kRejoinRampTicks));
  EXPECT_EQ(d.tick(kOthers, kOthers), kOthers);
  EXPECT_EQ(d.a.ramp()[0], 1.0);  // not allocated: no ramp in force
  for (int n = 1; n < WheelAdmission::kRejoinStates; ++n) {
    EXPECT_EQ(d.tick(kAll, kAll), kOthers);
  }
  EXPECT_EQ(d.tick(kAll, kAll), kAll);
  EXPECT_DOUBLE_EQ(d.a.ramp()[0], 1.0 / static_cast<double>(WheelAdmission::kRejoinRampTicks));
}

}  // namespace
}  // namespace ev4wd

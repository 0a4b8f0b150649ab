// The allocator's wheel set of a tick (WheelSet): from liveliness, freshness, own stalls and drive faults to the
// wheels allocated over and the stuck ones given as known disturbances.
#include <gtest/gtest.h>

#include <cstdint>

#include "wheelset/wheel_set.hpp"

namespace ev4wd {
namespace {

constexpr std::uint32_t kAll = 0xFU;
constexpr std::uint32_t kFr = 1U << 1;
constexpr std::uint32_t kNotFr = kAll & ~kFr;

struct Driver {
  WheelSet set;
  std::uint64_t k = 0;

  /// One tick: every wheel sends a new state (fr's health `fr_health`).
  WheelChoice tick(std::uint32_t live, std::uint32_t fresh, std::uint32_t fr_health = 0, bool recovering = false) {
    WheelSighting s;
    s.k = k;
    s.now_ns = static_cast<int64_t>(k) * 1'000'000;
    s.seen_live = live;
    s.seen_fresh = fresh;
    s.fresh = fresh;
    s.recovering = recovering;
    for (std::size_t w = 0; w < kWheels; ++w) {
      s.state_step[w] = k + 1;
    }
    s.state_health[1] = fr_health;
    ++k;
    return set.tick(s);
  }
};

TEST(WheelSet, TheWheelsAliveAndFreshAreAllocatedOver) {
  Driver d;
  EXPECT_EQ(d.tick(kAll, kAll).alive, kAll);
  EXPECT_EQ(d.tick(kAll, kNotFr).alive, kNotFr);  // stale
  EXPECT_EQ(d.tick(kAll, kAll).alive, kAll);      // back at once
  EXPECT_EQ(d.set.losses().json()["wheels"]["fr"]["exclusions"], 1);
}

TEST(WheelSet, EveryLiveWheelStaleAtOnceKeepsThePreviousSetAndIsCountedAsAStall) {
  Driver d;
  d.tick(kAll, kAll);
  d.tick(kAll, kNotFr);
  const WheelChoice c = d.tick(kAll, 0);
  EXPECT_EQ(c.alive, kNotFr);
  EXPECT_EQ(d.set.losses().stall_ticks(), 1U);
}

TEST(WheelSet, AWheelReportingTorqueLostIsLeftOutAndMustRejoin) {
  Driver d;
  d.tick(kAll, kAll);
  const WheelChoice c = d.tick(kAll, kAll, wheel_health::kTorqueLost);
  EXPECT_EQ(c.alive, kNotFr);
  EXPECT_EQ(c.stuck, 0U);
  for (int n = 1; n < WheelAdmission::kRejoinStates; ++n) {
    EXPECT_EQ(d.tick(kAll, kAll).alive, kNotFr);
  }
  EXPECT_EQ(d.tick(kAll, kAll).alive, kAll);
  EXPECT_LT(d.set.ramp()[1], 1.0);
  EXPECT_EQ(d.set.losses().json()["wheels"]["fr"]["readmissions"], 1);
}

TEST(WheelSet, AStuckWheelIsNotAllocatedButGivenAsAKnownDisturbance) {
  Driver d;
  d.tick(kAll, kAll);
  const WheelChoice c = d.tick(kAll, kAll, wheel_health::kTorqueStuck);
  EXPECT_EQ(c.alive, kNotFr);
  EXPECT_EQ(c.stuck, kFr);
  const WheelChoice stale = d.tick(kAll, kNotFr, wheel_health::kTorqueStuck);
  EXPECT_EQ(stale.stuck, 0U);  // a stuck wheel that is not fresh is not known either
}

TEST(WheelSet, LivelinessThatLapsedInsideAnOwnStallIsKeptWhileRecovering) {
  Driver d;
  d.tick(kAll, kAll);
  EXPECT_EQ(d.tick(kNotFr, kAll, 0, /*recovering=*/true).alive, kAll);  // the lapse is this process's own
  EXPECT_EQ(d.set.losses().json()["wheels"]["fr"]["liveliness_losses"], 0);
  EXPECT_EQ(d.tick(kNotFr, kAll).alive, kNotFr);  // still lapsed after the recovery: lost
  EXPECT_EQ(d.set.losses().json()["wheels"]["fr"]["liveliness_losses"], 1);
}

}  // namespace
}  // namespace ev4wd

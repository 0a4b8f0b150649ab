// The log of lost, excluded and readmitted wheels (WheelLossLog): its counts and records, read from its JSON.
#include <gtest/gtest.h>

#include <cstdint>

#include "wheelset/wheel_loss_log.hpp"

namespace ev4wd {
namespace {

constexpr std::uint32_t kAll = 0xFU;
constexpr std::uint32_t kRr = 1U << 3;
constexpr std::uint32_t kNotRr = kAll & ~kRr;
constexpr int64_t kPeriodNs = 1'000'000;

int64_t stamp(std::uint64_t k) {
  return 5'000'000'000 + static_cast<int64_t>(k) * kPeriodNs;
}

TEST(WheelLossLog, ARunWithoutLossesCountsEveryTickOverFourWheels) {
  WheelLossLog log;
  for (std::uint64_t k = 0; k < 10; ++k) {
    log.tick(k, stamp(k), kAll, kAll);
  }
  const nlohmann::json j = log.json();
  EXPECT_EQ(j["ticks"], 10);
  EXPECT_EQ(j["stall_ticks"], 0);
  EXPECT_EQ(j["ticks_by_wheels_allocated"]["4"], 10);
  EXPECT_EQ(j["ticks_by_wheels_allocated"]["3"], 0);
  for (const char* w : {"fl", "fr", "rl", "rr"}) {
    EXPECT_EQ(j["wheels"][w]["liveliness_losses"], 0) << w;
    EXPECT_EQ(j["wheels"][w]["exclusions"], 0) << w;
    EXPECT_EQ(j["wheels"][w]["readmissions"], 0) << w;
    EXPECT_TRUE(j["wheels"][w]["alive_at_end"]) << w;
    EXPECT_TRUE(j["wheels"][w]["allocated_at_end"]) << w;
    EXPECT_FALSE(j["wheels"][w].contains("lost_step")) << w;
  }
}

TEST(WheelLossLog, AnExclusionWithoutLossIsCountedWithItsStepAndStamp) {
  WheelLossLog log;
  log.tick(0, stamp(0), kAll, kAll);
  log.tick(1, stamp(1), kAll, kNotRr);  // stale: left out, still alive
  log.tick(2, stamp(2), kAll, kNotRr);
  log.tick(3, stamp(3), kAll, kAll);
  const nlohmann::json rr = log.json()["wheels"]["rr"];
  EXPECT_EQ(rr["liveliness_losses"], 0);
  EXPECT_EQ(rr["exclusions"], 1);
  EXPECT_EQ(rr["ticks_excluded"], 2);
  EXPECT_EQ(rr["excluded_since_step"], 1);
  EXPECT_EQ(rr["excluded_since_stamp_ns"], stamp(1));
  ASSERT_EQ(rr["exclusion_events"].size(), 1U);
  EXPECT_EQ(rr["exclusion_events"][0]["step"], 1);
  EXPECT_EQ(rr["readmissions"], 0);  // back from a short staleness: no readmission
  EXPECT_EQ(log.json()["ticks_by_wheels_allocated"]["3"], 2);
}

TEST(WheelLossLog, ALossAndAReadmissionAreRecordedAsOneRejoin) {
  WheelLossLog log;
  log.tick(0, stamp(0), kAll, kAll);
  log.tick(1, stamp(1), kAll, kNotRr);    // excluded (stale) first
  log.tick(2, stamp(2), kNotRr, kNotRr);  // then its liveliness is lost
  log.tick(3, stamp(3), kAll, kNotRr);    // alive again (a restarted process), not yet admitted
  log.readmitted(3, 4, stamp(4));
  log.tick(4, stamp(4), kAll, kAll);
  const nlohmann::json rr = log.json()["wheels"]["rr"];
  EXPECT_EQ(rr["liveliness_losses"], 1);
  EXPECT_EQ(rr["lost_step"], 2);
  EXPECT_EQ(rr["lost_stamp_ns"], stamp(2));
  ASSERT_EQ(rr["loss_events"].size(), 1U);
  EXPECT_EQ(rr["loss_events"][0]["stamp_ns"], stamp(2));
  EXPECT_EQ(rr["exclusions"], 1);
  EXPECT_EQ(rr["ticks_excluded"], 3);
  EXPECT_EQ(rr["readmissions"], 1);
  ASSERT_EQ(rr["rejoins"].size(), 1U);
  EXPECT_EQ(rr["rejoins"][0]["excluded_step"], 1);
  EXPECT_EQ(rr["rejoins"][0]["excluded_stamp_ns"], stamp(1));
  EXPECT_EQ(rr["rejoins"][0]["readmitted_step"], 4);
  EXPECT_EQ(rr["rejoins"][0]["readmitted_stamp_ns"], stamp(4));
  EXPECT_TRUE(rr["alive_at_end"]);
  EXPECT_TRUE(rr["allocated_at_end"]);
  EXPECT_EQ(log.json()["wheels"]["fl"]["exclusions"], 0);
}

TEST(WheelLossLog, EveryLossAndExclusionIsCountedAndTheFirstKEventsRecorded) {
  WheelLossLog log;
  const std::uint64_t n = WheelLossLog::kEvents + 10;
  std::uint64_t k = 0;
  for (std::uint64_t i = 0; i < n; ++i, k += 2) {
    log.tick(k, stamp(k), kNotRr, kNotRr);
    log.tick(k + 1, stamp(k + 1), kAll, kAll);
  }
  const nlohmann::json rr = log.json()["wheels"]["rr"];
  EXPECT_EQ(rr["liveliness_losses"], n);
  EXPECT_EQ(rr["exclusions"], n);
  EXPECT_EQ(rr["loss_events"].size(), WheelLossLog::kEvents);
  EXPECT_EQ(rr["exclusion_events"].size(), WheelLossLog::kEvents);
  EXPECT_EQ(rr["lost_step"], 2 * (n - 1));  // the last loss, recorded or not
}

TEST(WheelLossLog, StallTicksAndWheelsKeptThroughAnOwnStallAreCounted) {
  WheelLossLog log;
  const rt::OwnStall s{};
  log.stalled();
  log.stalled();
  log.own_stall_tick(0, true, kRr, s);
  log.own_stall_tick(1, true, kRr, s);
  log.own_stall_tick(2, false, 0, s);
  EXPECT_EQ(log.stall_ticks(), 2U);
  const nlohmann::json j = log.json();
  EXPECT_EQ(j["stall_ticks"], 2);
  EXPECT_EQ(j["wheels"]["rr"]["own_stall_ticks_kept"], 2);
  EXPECT_EQ(j["wheels"]["fl"]["own_stall_ticks_kept"], 0);
}

}  // namespace
}  // namespace ev4wd

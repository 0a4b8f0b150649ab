// OwnStallTracker: a gap in the loop's own ticks is a stall of its own (its start and end steps, its length); while
// the loop catches up and for a grace after it, the input lapses are its own (the inputs alive before the stall are
// kept); after the grace an input that stayed lost is lost; short late ticks on a loaded machine are not stalls.
#include "rt/own_stall.hpp"

#include <gtest/gtest.h>

#include <array>

#include <nlohmann/json.hpp>

namespace {

using ev4wd::rt::OwnStallConfig;
using ev4wd::rt::OwnStallTracker;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriod = kMs;
constexpr std::int64_t kEpoch = 1'000'000 * kMs;
constexpr std::uint32_t kAll = 0xFU;

std::int64_t due(std::uint64_t k) {
  return kEpoch + static_cast<std::int64_t>(k) * kPeriod;
}

/// Ticks k0 .. k1 - 1 on time (judged 100 us after due).
void on_time(OwnStallTracker& t, std::uint64_t k0, std::uint64_t k1) {
  for (std::uint64_t k = k0; k < k1; ++k) {
    t.tick(k, due(k), due(k) + 100'000);
  }
}

TEST(OwnStall, TicksOnTimeAndLateOnesBelowTheGapAreNoStall) {
  OwnStallTracker t;
  on_time(t, 0, 100);
  // a loaded machine: ticks 4 ms late (gap 5 ms), below the 10 ms gap
  for (std::uint64_t k = 100; k < 110; ++k) {
    EXPECT_FALSE(t.tick(k, due(k), due(k) + 4 * kMs));
  }
  on_time(t, 110, 200);
  EXPECT_EQ(t.count(), 0U);
  EXPECT_FALSE(t.recovering(due(200)));
  EXPECT_EQ(t.mask_own_lapses(0x3U, due(200)), 0x3U) << "outside a stall a lapse is the input's";
}

TEST(OwnStall, AStoppedLoopIsOneStallWithItsStepsAndLength) {
  OwnStallTracker t;
  on_time(t, 0, 3000);
  // stopped 150 ms after its judgement of tick 2999: the next tick (3000) is judged 150 ms later, then the loop
  // races through the ticks it missed (20 us each) until it is back on time
  const std::int64_t resume = due(2999) + 100'000 + 150 * kMs;
  EXPECT_TRUE(t.tick(3000, due(3000), resume));
  EXPECT_TRUE(t.recovering(resume));
  std::uint64_t k = 3001;
  std::int64_t now = resume;
  while (now - due(k) >= 2 * kMs) {
    now += 20'000;
    EXPECT_FALSE(t.tick(k, due(k), now));
    ++k;
  }
  const std::uint64_t caught_up = k;
  t.tick(k, due(k), now + 10'000);
  on_time(t, k + 1, 4000);
  ASSERT_EQ(t.count(), 1U);
  EXPECT_EQ(t.last().step_before, 2999U);
  EXPECT_EQ(t.last().step_resumed, 3000U);
  EXPECT_EQ(t.last().gap_ns(), 150 * kMs);
  EXPECT_EQ(t.longest_ns(), 150 * kMs);
  EXPECT_EQ(t.last().caught_up_step, caught_up);
  const nlohmann::json j = t.json();
  EXPECT_EQ(j["count"], 1);
  EXPECT_DOUBLE_EQ(j["longest_ms"].get<double>(), 150.0);
  ASSERT_EQ(j["stalls"].size(), 1U);
  EXPECT_EQ(j["stalls"][0]["step_before"], 2999);
  EXPECT_EQ(j["stalls"][0]["step_resumed"], 3000);
  EXPECT_EQ(j["stalls"][0]["caught_up_step"], caught_up);
}

TEST(OwnStall, LapsesDuringTheCatchUpAndTheGraceAreTheLoopsOwn) {
  OwnStallTracker t;  // grace 20 ms after the loop is back on time
  for (std::uint64_t k = 0; k < 1000; ++k) {
    t.tick(k, due(k), due(k) + 100'000);
    EXPECT_EQ(t.mask_own_lapses(kAll, due(k) + 100'000), kAll);
  }
  // 150 ms stopped; on resume every lease expired in this process's view: nothing alive
  const std::int64_t resume = due(999) + 150 * kMs;
  t.tick(1000, due(1000), resume);
  EXPECT_EQ(t.mask_own_lapses(0U, resume), kAll) << "the wheels alive before the stall are kept";
  // caught up at once (a loop that skips to the present); the grace runs 20 ms from there
  const std::uint64_t k1 = 1149;
  t.tick(k1, due(k1), due(k1) + 100'000);
  EXPECT_EQ(t.mask_own_lapses(0x1U, due(k1) + 100'000), kAll);
  EXPECT_EQ(t.mask_own_lapses(0x7U, due(k1) + 19 * kMs), kAll) << "fl, fr, rl back; rr still inside the grace";
  // after the grace: what is still lost is lost (rr died during the stall)
  EXPECT_FALSE(t.recovering(due(k1) + 21 * kMs));
  EXPECT_EQ(t.mask_own_lapses(0x7U, due(k1) + 21 * kMs), 0x7U);
}

TEST(OwnStall, AnInputLostBeforeTheStallStaysLost) {
  OwnStallTracker t;
  on_time(t, 0, 500);
  EXPECT_EQ(t.mask_own_lapses(0xBU, due(499) + 100'000), 0xBU);  // rl lost before the stall
  const std::int64_t resume = due(499) + 100 * kMs;
  t.tick(500, due(500), resume);
  EXPECT_EQ(t.mask_own_lapses(0U, resume), 0xBU) << "rl's loss was not this loop's";
}

TEST(OwnStall, LivelinessAndFreshnessAreKeptApart) {
  // rr was stale for a tick right before the stall (a loaded machine) while its lease held: its lease lapse in the
  // stall is the loop's own, its freshness is judged as it comes
  OwnStallTracker t;
  ev4wd::rt::OwnLapses live;
  ev4wd::rt::OwnLapses fresh;
  on_time(t, 0, 500);
  EXPECT_EQ(live.filter(kAll, t.recovering(due(499))), kAll);
  EXPECT_EQ(fresh.filter(0x7U, t.recovering(due(499))), 0x7U);
  const std::int64_t resume = due(499) + 150 * kMs;
  t.tick(500, due(500), resume);
  EXPECT_EQ(live.filter(0U, t.recovering(resume)), kAll);
  EXPECT_EQ(fresh.filter(0U, t.recovering(resume)), 0x7U);
  EXPECT_EQ(fresh.filter(0xFU, t.recovering(resume)), kAll) << "rr fresh again";
}

TEST(OwnStall, TheRunningAgeOfASampleLeavesTheGapOut) {
  OwnStallTracker t;
  on_time(t, 0, 1000);
  const std::int64_t before = due(999);  // a sample taken 100 us before the last judgement before the stall
  const std::int64_t resume = due(999) + 100'000 + 150 * kMs;
  EXPECT_EQ(t.running_age_ns(before, due(999) + 100'000), 100'000);
  t.tick(1000, due(1000), resume);
  EXPECT_EQ(t.running_age_ns(before, resume), 100'000) << "the 150 ms gap is not the sample's age";
  EXPECT_EQ(t.running_age_ns(before, resume + 6 * kMs), 6 * kMs + 100'000) << "stale 5 periods after it, as always";
  EXPECT_EQ(t.running_age_ns(resume + kMs, resume + 3 * kMs), 2 * kMs) << "a sample taken after it: its own age";
}

TEST(OwnStall, FreshnessIsJudgedOnRunningTimeAndNeverSeenIsNeitherFreshNorStale) {
  OwnStallTracker t;
  on_time(t, 0, 1000);
  const std::int64_t resume = due(999) + 100'000 + 150 * kMs;
  t.tick(1000, due(1000), resume);
  // fl: taken just before the stall; fr: 7 ms before it; rl: never; rr: after the stall, 1 ms ago
  const std::array<std::int64_t, 4> taken{due(999), due(999) + 100'000 - 7 * kMs, 0, resume + kMs};
  const std::int64_t max_age = 5 * kPeriod;
  const ev4wd::rt::Freshness f = t.freshness(taken, resume + 2 * kMs, max_age);
  EXPECT_EQ(f.seen, 0xBU) << "rl sent nothing: not seen";
  EXPECT_EQ(f.fresh, 0x9U) << "fl fresh (the gap is not its age), fr stale (older than 5 periods before it)";
  EXPECT_EQ(f.stale(), 0x2U);
  // 6 ms of running time after the stall fl is stale too, as it would be without the stall
  const ev4wd::rt::Freshness later = t.freshness(taken, resume + 6 * kMs, max_age);
  EXPECT_EQ(later.fresh, 0x8U);
  EXPECT_EQ(later.stale(), 0x3U);
  // the bound is inclusive: a sample exactly max_age old is fresh
  const std::array<std::int64_t, 1> one{resume + kMs};
  EXPECT_EQ(t.freshness(one, resume + kMs + max_age, max_age).fresh, 0x1U);
  EXPECT_EQ(t.freshness(one, resume + kMs + max_age + 1, max_age).fresh, 0x0U);
}

TEST(OwnStall, AnOverloadedCatchUpEndsAfterItsBound) {
  OwnStallConfig c;
  c.max_catch_up_ns = 50 * kMs;
  OwnStallTracker t(c);
  on_time(t, 0, 100);
  const std::int64_t resume = due(99) + 200 * kMs;
  t.tick(100, due(100), resume);
  // every tick takes 1 ms: the loop never gets back on time
  std::int64_t now = resume;
  std::uint64_t k = 101;
  for (; now - resume <= 50 * kMs; ++k) {
    now += kMs;
    t.tick(k, due(k), now);
    EXPECT_TRUE(t.recovering(now) || now - resume > 50 * kMs);
  }
  EXPECT_FALSE(t.recovering(now + c.grace_ns + kMs)) << "a dead input is still found on an overloaded machine";
}

TEST(OwnStall, TheLongStallIsKeptAmongManyShortOnes) {
  // a loaded machine: 3 x kKept stalls of 12 ms, then the 150 ms one a fault made, then kKept more short ones
  OwnStallTracker t;
  std::int64_t now = kEpoch;
  std::uint64_t k = 0;
  auto stall = [&](std::int64_t gap_ms) {
    now += kMs;
    t.tick(k, now, now);
    ++k;
    now += gap_ms * kMs;
    t.tick(k, now, now);
    ++k;
  };
  for (std::size_t i = 0; i < 3 * OwnStallTracker::kKept; ++i) {
    stall(12);
  }
  const std::uint64_t long_step = k + 1;
  stall(150);
  for (std::size_t i = 0; i < OwnStallTracker::kKept; ++i) {
    stall(12);
  }
  EXPECT_EQ(t.count(), 4 * OwnStallTracker::kKept + 1);
  EXPECT_EQ(t.longest_ns(), 150 * kMs);
  const nlohmann::json j = t.json();
  ASSERT_EQ(j["stalls"].size(), OwnStallTracker::kKept);
  int longs = 0;
  std::int64_t prev_start = 0;
  for (const auto& s : j["stalls"]) {
    longs += s["gap_ms"].get<double>() > 100.0 ? 1 : 0;
    if (s["gap_ms"].get<double>() > 100.0) {
      EXPECT_EQ(s["step_resumed"], long_step);
    }
    EXPECT_GT(s["start_stamp_ns"].get<std::int64_t>(), prev_start) << "in time order";
    prev_start = s["start_stamp_ns"].get<std::int64_t>();
  }
  EXPECT_EQ(longs, 1);
}

}  // namespace

#include <gtest/gtest.h>

#include "dds/staleness.hpp"

namespace ev4wd::dds {
namespace {

TEST(Staleness, NeverSeenSlotIsStale) {
  Staleness<4> s;
  EXPECT_FALSE(s.fresh_by_time(0, 0, 1000));
  EXPECT_FALSE(s.fresh_by_step(0, 0, 1));
  EXPECT_EQ(s.fresh_mask_by_time(0, 1000), 0U);
}

TEST(Staleness, SlotIsFreshUntilMaxAgeThenStale) {
  constexpr int64_t kMaxAge_ns = 5'000'000;
  Staleness<4> s;
  s.mark(1, 100, 7);
  EXPECT_TRUE(s.fresh_by_time(1, 100 + kMaxAge_ns, kMaxAge_ns));
  EXPECT_FALSE(s.fresh_by_time(1, 101 + kMaxAge_ns, kMaxAge_ns));
  EXPECT_EQ(s.fresh_mask_by_time(100, kMaxAge_ns), 0b0010U);
}

TEST(Staleness, LockstepSlotIsStaleWhenItLagsMoreThanTheAllowedSteps) {
  Staleness<4> s;
  for (std::size_t w = 0; w < 4; ++w) {
    s.mark(w, 0, 10);
  }
  s.mark(3, 0, 8);
  EXPECT_EQ(s.fresh_mask_by_step(10, 0), 0b0111U);
  EXPECT_EQ(s.fresh_mask_by_step(10, 2), 0b1111U);
  EXPECT_EQ(s.last_step(3), 8U);
}

}  // namespace
}  // namespace ev4wd::dds

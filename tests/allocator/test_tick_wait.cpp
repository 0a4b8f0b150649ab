// The tick's wait for the wheel states (wait_for_tick_states): complete at once when every expected state is in;
// otherwise it blocks, without the caller's lock, for at most what is left until the wait's end, and gives up then.
#include "allocator/tick_wait.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace ev4wd::svc {
namespace {

/// A lock that says whether it is held.
struct FakeLock {
  bool held = true;
  void lock() {
    EXPECT_FALSE(held);
    held = true;
  }
  void unlock() {
    EXPECT_TRUE(held);
    held = false;
  }
};

TEST(TickWait, CompleteStatesEndTheWaitAtOnce) {
  FakeLock lock;
  int blocks = 0;
  std::int64_t t = 1000;
  EXPECT_TRUE(wait_for_tick_states(
      lock, 5000, [] { return 0U; }, [&](std::int64_t) { ++blocks; }, [&] { return t; }));
  EXPECT_EQ(blocks, 0);
  EXPECT_TRUE(lock.held);
}

TEST(TickWait, ItBlocksWithoutTheLockUntilTheLastStateArrives) {
  FakeLock lock;
  std::int64_t t = 1000;
  int takes = 0;
  std::vector<std::int64_t> lefts;
  const bool complete = wait_for_tick_states(
      lock, 5000,
      [&] {
        EXPECT_TRUE(lock.held) << "the states are taken under the lock";
        ++takes;
        return takes < 3 ? 0x4U : 0U;  // rl's state arrives during the second block
      },
      [&](std::int64_t left_ns) {
        EXPECT_FALSE(lock.held) << "never blocks holding the lock";
        lefts.push_back(left_ns);
        t += 300;
      },
      [&] { return t; });
  EXPECT_TRUE(complete);
  EXPECT_TRUE(lock.held);
  EXPECT_EQ(takes, 3);
  EXPECT_EQ(lefts, (std::vector<std::int64_t>{4000, 3700}));
}

TEST(TickWait, AMissingStateIsGivenUpAtTheWaitsEnd) {
  FakeLock lock;
  std::int64_t t = 1000;
  int blocks = 0;
  const bool complete = wait_for_tick_states(
      lock, 2000, [] { return 0x8U; },
      [&](std::int64_t left_ns) {
        ++blocks;
        t += left_ns;  // the waitset timed out
      },
      [&] { return t; });
  EXPECT_FALSE(complete);
  EXPECT_EQ(blocks, 1);
  EXPECT_TRUE(lock.held);
  EXPECT_EQ(t, 2000);
}

TEST(TickWait, AWaitThatEndedBeforeItBeganStillTakesWhatArrived) {
  FakeLock lock;
  int takes = 0;
  EXPECT_FALSE(wait_for_tick_states(
      lock, 2000,
      [&] {
        ++takes;
        return 0x1U;
      },
      [](std::int64_t) { ADD_FAILURE() << "no block past the end"; }, [] { return std::int64_t{2500}; }));
  EXPECT_EQ(takes, 1);
}

}  // namespace
}  // namespace ev4wd::svc

// The control path does not allocate: after warm-up, write + take of a fixed-size sample makes no heap
// allocation in the calling thread (tests/support's counter, read for this thread only).
// Its own executable, so the interposition touches no other test.
#include <gtest/gtest.h>

#include <cstddef>

#include "alloc_counter.hpp"
#include "dds/all.hpp"
#include "test_domain.hpp"

namespace ev4wd::dds {
namespace {

constexpr int kWarmup = 1000;
constexpr int kSamples = 10000;

template <typename T>
long allocations_per_write_take_loop() {
  Participant participant(testing::private_domain());
  Topic<T> topic(participant, Clock::kLockstep);
  Reader<T> reader(participant, topic);
  Writer<T> writer(participant, topic, "wheel=fl");  // WheelState: a writer names its wheel (its partition, qos.hpp)
  T sent{};
  T received{};
  for (int i = 0; i < kWarmup; ++i) {
    sent.step = static_cast<unsigned long long>(i);
    EXPECT_GE(writer.write(sent), 0);
    EXPECT_EQ(reader.take_one(received), 1);
  }
  const std::size_t before = ::ev4wd::testing::thread_allocation_count();
  int failures = 0;
  for (int i = 0; i < kSamples; ++i) {
    sent.step = static_cast<unsigned long long>(i);
    failures += writer.write(sent) < 0 ? 1 : 0;
    failures += reader.take_one(received) != 1 ? 1 : 0;
  }
  const std::size_t after = ::ev4wd::testing::thread_allocation_count();
  EXPECT_EQ(failures, 0);
  return static_cast<long>(after - before);
}

// Measured: Cyclone's serdata starts at 128 bytes of payload; a sample that serialises to more grows the buffer
// (malloc + realloc per write), whatever the 256-byte pool limit suggests. WheelState carries the step's
// energies and applied voltages for the recorder (the distributed run's ledger) and is 208 bytes: two
// allocations per write (take: none). This pins it; see docs/services.md for the trade-off.
TEST(DdsNoAlloc, WheelStateAbove128BytesCostsCycloneTwoAllocationsPerWrite) {
  static_assert(sizeof(ev4wd_WheelState) > 128);
  EXPECT_EQ(allocations_per_write_take_loop<ev4wd_WheelState>(), 2L * kSamples);
}

// Cyclone 0.10 pools serialised samples only up to 256 bytes (MAX_SIZE_FOR_POOL in its default serdata);
// VehicleState is 288 bytes, so every write costs one malloc and one realloc inside Cyclone (take costs none).
// This test pins the fact down; it fails (and should then be changed to 0) once VehicleState fits the pool.
TEST(DdsNoAlloc, VehicleStateAbove256BytesCostsCycloneTwoAllocationsPerWrite) {
  static_assert(sizeof(ev4wd_VehicleState) > 256);
  EXPECT_EQ(allocations_per_write_take_loop<ev4wd_VehicleState>(), 2L * kSamples);
}

TEST(DdsNoAlloc, OtherControlPathTypesFitCyclonesSampleSizePool) {
  static_assert(sizeof(ev4wd_WheelCommand) <= 256 && sizeof(ev4wd_WheelState) <= 256 &&
                sizeof(ev4wd_MotionDemand) <= 256 && sizeof(ev4wd_AllocatorStatus) <= 256);
  EXPECT_EQ(allocations_per_write_take_loop<ev4wd_MotionDemand>(), 0);
  EXPECT_EQ(allocations_per_write_take_loop<ev4wd_AllocatorStatus>(), 0);
}

TEST(DdsNoAlloc, WriteAndTakeOfWheelCommandDoNotAllocate) {
  EXPECT_EQ(allocations_per_write_take_loop<ev4wd_WheelCommand>(), 0);
}

}  // namespace
}  // namespace ev4wd::dds

// A real-time loop's ticks (runtime/ticks.hpp): the run's timer from RUN_START's epoch, the period and the phase; a
// wake-up's lateness booked and a tick woken more than a period late counted; the names the intake logs. No timing
// judged: the ticks slept for are long past.
#include "runtime/ticks.hpp"

#include <gtest/gtest.h>

#include "runtime/intake.hpp"

namespace ev4wd::svc {
namespace {

constexpr std::int64_t kMs = 1'000'000;

static_assert(sample_name<ev4wd_VehicleState>() == "VehicleState");
static_assert(sample_name<ev4wd_WheelState>() == "WheelState");
static_assert(sample_name<ev4wd_AllocatorStatus>() == "AllocatorStatus");

TEST(LoopTicks, TheTimerIsTheRunsEpochPeriodAndTheServicesPhase) {
  ev4wd_RunControl start{};
  start.stamp_ns = 5'000 * kMs;
  ServiceOptions o;
  o.phase_us = 250.0;
  rt::LatencyHistogram late;
  const LoopTicks ticks(start, 1e-3, o, late);
  EXPECT_EQ(ticks.timer().period_ns(), kMs);
  EXPECT_EQ(ticks.timer().due_ns(0), 5'000 * kMs + 250'000);
  EXPECT_EQ(ticks.timer().due_ns(3), 5'003 * kMs + 250'000);
  const PeriodicTimer t = run_timer(start, 2e-3, ServiceOptions{});
  EXPECT_EQ(t.period_ns(), 2 * kMs);
  EXPECT_EQ(t.due_ns(1), 5'002 * kMs);
}

TEST(LoopTicks, AWakeUpMoreThanAPeriodLateIsBookedAndCounted) {
  ev4wd_RunControl start{};
  start.stamp_ns = now_ns() - 1'000 * kMs;  // the run began a second ago: ticks 0 .. 999 are past
  rt::LatencyHistogram late;
  LoopTicks ticks(start, 1e-3, ServiceOptions{}, late);
  ticks.sleep_until(0);
  ticks.sleep_until(10);
  EXPECT_EQ(late.count(), 2U);
  EXPECT_EQ(ticks.late_ticks(), 2U);
  EXPECT_GE(late.max_us(), 1e6) << "tick 0 was a second late";
}

}  // namespace
}  // namespace ev4wd::svc

// AllocatorInputs: lockstep keeps a sample of the step in progress or a later one, never an older one, and acts on
// step k once every input of k is in; real time keeps the latest; what step k still waits for; the states of a
// real-time tick; the wheels' loop latency and deadline misses as the status reports them.
#include "allocator/inputs.hpp"

#include <gtest/gtest.h>

#include "runtime/shell.hpp"

namespace ev4wd::svc {
namespace {

ev4wd_VehicleState vehicle(std::uint64_t step) {
  ev4wd_VehicleState v{};
  v.step = step;
  v.vx_m_s = 10.0 + static_cast<double>(step);
  return v;
}
ev4wd_MotionDemand demand(std::uint64_t step) {
  ev4wd_MotionDemand d{};
  d.step = step;
  d.fx_total_n = 100.0 * static_cast<double>(step);
  return d;
}
ev4wd_WheelState state(std::size_t wheel, std::uint64_t step) {
  ev4wd_WheelState s{};
  s.wheel = static_cast<std::uint16_t>(wheel);
  s.step = step;
  s.torque_nm = static_cast<double>(wheel) + 0.5;
  return s;
}

TEST(AllocatorInputs, LockstepActsOnAStepOnceEveryInputOfItIsIn) {
  AllocatorInputs in;
  const std::uint64_t k = 7;
  EXPECT_FALSE(in.complete_at(k));
  EXPECT_EQ(in.waiting(k), waiting::kVehicleState | waiting::kMotionDemand | (0xFU * waiting::kWheelState0));
  in.offer(vehicle(k), k, false);
  in.offer(demand(k), k, false);
  for (std::size_t w = 0; w < 3; ++w) {
    EXPECT_TRUE(in.offer(state(w, k), k, false, 1000 + static_cast<std::int64_t>(w)));
  }
  EXPECT_FALSE(in.complete_at(k));
  EXPECT_EQ(in.wheels_at(k), 0x7U);
  EXPECT_EQ(in.waiting(k), waiting::kWheelState0 << 3) << "only rr's state is missing";
  EXPECT_TRUE(in.offer(state(3, k), k, false, 1003));
  EXPECT_TRUE(in.complete_at(k));
  EXPECT_EQ(in.waiting(k), 0U);
  EXPECT_EQ(in.vehicle().vx_m_s, 17.0);
  EXPECT_EQ(in.demand().fx_total_n, 700.0);
  EXPECT_EQ(in.wheels()[3].torque_nm, 3.5);
}

TEST(AllocatorInputs, LockstepNeverTakesAnOlderSampleAndKeepsALaterOne) {
  AllocatorInputs in;
  in.offer(vehicle(5), 5, false);
  in.offer(vehicle(4), 5, false);
  EXPECT_EQ(in.vehicle().step, 5U) << "an older VehicleState is dropped";
  EXPECT_FALSE(in.offer(state(1, 4), 5, false, 2000));
  EXPECT_FALSE(in.staleness().seen(1)) << "a dropped state marks no freshness";
  EXPECT_TRUE(in.offer(state(1, 6), 5, false, 2001));
  EXPECT_EQ(in.wheels_at(5), 0U);
  EXPECT_EQ(in.wheels_at(6), 0x2U) << "a later state waits for its step";
  in.offer(demand(6), 5, false);
  EXPECT_EQ(in.demand().step, 6U);
}

TEST(AllocatorInputs, RealTimeKeepsTheLatestAndMarksWhenAStateWasTaken) {
  AllocatorInputs in;
  EXPECT_FALSE(in.have_vehicle_and_demand());
  in.offer(vehicle(9), 20, true);
  EXPECT_FALSE(in.have_vehicle_and_demand());
  in.offer(demand(3), 20, true);
  EXPECT_TRUE(in.have_vehicle_and_demand()) << "real time takes any step";
  EXPECT_TRUE(in.offer(state(2, 4), 20, true, 123'456));
  EXPECT_TRUE(in.staleness().seen(2));
  EXPECT_EQ(in.staleness().taken_ns()[2], 123'456);
  EXPECT_EQ(in.staleness().taken_ns()[0], 0) << "never seen";
}

TEST(AllocatorInputs, ATicksStatesAreThoseTheWheelsPublishedAtThatTick) {
  AllocatorInputs in;
  in.offer(state(0, 11), 0, true, 1);  // published by fl at its tick 10
  in.offer(state(1, 10), 0, true, 1);  // fr's of tick 9: late
  in.offer(state(2, 12), 0, true, 1);  // rl already ahead
  EXPECT_EQ(in.wheels_of_tick(10), 0x5U);
  EXPECT_EQ(in.wheels_of_tick(9), 0x7U);
}

TEST(AllocatorInputs, TheStatusCarriesTheWorstWheelLatencyAndTheSumOfTheirMisses) {
  AllocatorInputs in;
  EXPECT_EQ(in.wheel_loop_latency_us(), 0.0);
  const double latency[] = {120.0, 480.5, 90.0, 300.0};
  for (std::size_t w = 0; w < 4; ++w) {
    ev4wd_WheelState s = state(w, 1);
    s.loop_latency_us = latency[w];
    s.deadline_misses = static_cast<std::uint32_t>(w) + 1U;
    in.offer(s, 0, true, 1);
  }
  EXPECT_EQ(in.wheel_loop_latency_us(), 480.5);
  EXPECT_EQ(in.wheel_deadline_misses(), 10U);
}

}  // namespace
}  // namespace ev4wd::svc

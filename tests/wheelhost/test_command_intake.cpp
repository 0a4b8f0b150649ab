// A hosted wheel's command intake (wheelhost/command_intake.hpp): only the allocator's valid commands for this wheel
// in an accepted mode are kept, every refusal counted; lockstep keeps the command of the wheel's step, real time the
// latest (a replaced one counted, the loop latency measured on commands computed from the last state); at a tick a
// stale command gives the safe state, a tick without a command from the last state is a deadline miss.
#include "wheelhost/command_intake.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "control/wheel_unit.hpp"

namespace ev4wd::svc {
namespace {

constexpr std::int64_t kMs = 1'000'000;

ev4wd_WheelCommand command(std::uint16_t wheel, std::uint64_t step, std::int64_t stamp_ns, std::int64_t state_ns) {
  ev4wd_WheelCommand c{};
  c.wheel = wheel;
  c.step = step;
  c.mode = ev4wd_MODE_TORQUE;
  c.torque_nm = 10.0 + static_cast<double>(step);
  c.stamp_ns = stamp_ns;
  c.state_stamp_ns = state_ns;
  return c;
}

TEST(CommandIntake, OnlyTheAllocatorsValidCommandsForThisWheelInAnAcceptedModeAreKept) {
  CommandIntake in;
  in.accepted_modes = command_mode_mask({"torque", "safe"});
  CommandBudget b;
  RateLimitedLog log;
  EXPECT_EQ(in.offer(command(2, 0, 0, 0), false, 2, 0, false, 0, b, log), CommandIntake::Verdict::kForeign);
  EXPECT_EQ(in.offer(command(1, 0, 0, 0), true, 2, 0, false, 0, b, log), CommandIntake::Verdict::kRefused)
      << "another wheel's";
  ev4wd_WheelCommand voltage = command(2, 0, 0, 0);
  voltage.mode = ev4wd_MODE_VOLTAGE;
  EXPECT_EQ(in.offer(voltage, true, 2, 0, false, 0, b, log), CommandIntake::Verdict::kRefused) << "mode refused";
  ev4wd_WheelCommand nan = command(2, 0, 0, 0);
  nan.torque_nm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(in.offer(nan, true, 2, 0, false, 0, b, log), CommandIntake::Verdict::kRefused);
  EXPECT_FALSE(in.have_cmd);
  EXPECT_EQ(in.offer(command(2, 0, 0, 0), true, 2, 0, false, 0, b, log), CommandIntake::Verdict::kKept);
  EXPECT_TRUE(in.have_cmd);
  EXPECT_EQ(in.taken, 5U);
  EXPECT_EQ(in.foreign, 1U);
  EXPECT_EQ(in.rejected, 4U);
}

TEST(CommandIntake, LockstepKeepsOnlyTheCommandOfTheWheelsStep) {
  CommandIntake in;
  CommandBudget b;
  RateLimitedLog log;
  EXPECT_EQ(in.offer(command(0, 4, 0, 0), true, 0, 5, false, 0, b, log), CommandIntake::Verdict::kOtherStep);
  EXPECT_FALSE(in.have_cmd);
  EXPECT_EQ(in.offer(command(0, 5, 0, 0), true, 0, 5, false, 0, b, log), CommandIntake::Verdict::kKept);
  EXPECT_EQ(in.cmd.torque_nm, 15.0);
  EXPECT_EQ(b.command_to_wheel.count(), 0U) << "no budget in lockstep";
}

TEST(CommandIntake, RealTimeKeepsTheLatestAndMeasuresTheLoopOnCommandsFromTheLastState) {
  CommandIntake in;
  CommandBudget b;
  RateLimitedLog log;
  in.last_state_stamp_ns = 100 * kMs;
  // computed from an older state: arrival hops booked, no loop latency
  in.offer(command(0, 7, 100 * kMs + 100'000, 99 * kMs), true, 0, 0, true, 100 * kMs + 200'000, b, log);
  EXPECT_EQ(in.latency.count(), 0U);
  EXPECT_EQ(b.command_to_wheel.count(), 1U);
  EXPECT_EQ(b.state_to_command.count(), 1U);
  // from the last state, 400 us after it was published; replaces the first before any tick applied it
  in.offer(command(0, 8, 100 * kMs + 300'000, 100 * kMs), true, 0, 0, true, 100 * kMs + 400'000, b, log);
  EXPECT_EQ(in.overwritten, 1U);
  EXPECT_EQ(in.latency.count(), 1U);
  EXPECT_DOUBLE_EQ(in.last_latency_us, 400.0);
  EXPECT_EQ(in.cmd.step, 8U);
  // a command sent before any state (stamp 0) is no latency
  in.offer(command(0, 9, 100 * kMs + 500'000, 0), true, 0, 0, true, 100 * kMs + 600'000, b, log);
  EXPECT_EQ(in.latency.count(), 1U);
  EXPECT_EQ(b.state_to_command.count(), 2U);
}

TEST(CommandIntake, ATickAppliesAFreshCommandOnceAndAStaleOneGivesTheSafeState) {
  CommandIntake in;
  CommandBudget b;
  RateLimitedLog log;
  const std::int64_t timeout = 5 * kMs;
  in.last_state_stamp_ns = 10 * kMs;
  in.offer(command(3, 1, 10 * kMs + 100'000, 10 * kMs), true, 3, 0, true, 10 * kMs + 200'000, b, log);
  CommandIntake::Applied a = in.at_tick(1, 0, 11 * kMs, timeout, b);
  EXPECT_EQ(a.cmd.mode, ev4wd_MODE_TORQUE);
  EXPECT_EQ(a.extra_health, 0U);
  EXPECT_EQ(in.deadline_misses, 0U) << "the command came from the last state";
  EXPECT_EQ(b.command_to_apply.count(), 1U);
  EXPECT_DOUBLE_EQ(b.command_to_apply.max_us(), 800.0);
  EXPECT_EQ(b.state_to_apply.count(), 1U);
  in.last_state_stamp_ns = 11 * kMs;  // a new state published, no command back for it
  a = in.at_tick(2, 0, 12 * kMs, timeout, b);
  EXPECT_EQ(in.deadline_misses, 1U);
  EXPECT_EQ(a.cmd.mode, ev4wd_MODE_TORQUE) << "still fresh: held";
  EXPECT_EQ(b.command_to_apply.count(), 1U) << "applied once";
  a = in.at_tick(7, 0, 16 * kMs, timeout, b);
  EXPECT_EQ(a.cmd.mode, ev4wd_MODE_SAFE);
  EXPECT_EQ(a.extra_health, wheel_health::kCommandStale);
  EXPECT_EQ(in.stale_steps, 1U);
  EXPECT_EQ(in.cmd.mode, ev4wd_MODE_TORQUE) << "the command held is not changed";
}

TEST(CommandIntake, TheFirstTickOfALoopIsNoDeadlineMissAndNoCommandIsTheSafeState) {
  CommandIntake in;
  CommandBudget b;
  const CommandIntake::Applied a = in.at_tick(50, 50, 1000 * kMs, 5 * kMs, b);
  EXPECT_EQ(in.deadline_misses, 0U);
  EXPECT_EQ(a.cmd.mode, ev4wd_MODE_SAFE);
  EXPECT_EQ(in.stale_steps, 1U);
  in.at_tick(51, 50, 1001 * kMs, 5 * kMs, b);
  EXPECT_EQ(in.deadline_misses, 1U);
}

TEST(CommandIntake, TheModeNamesMapToTheirBits) {
  EXPECT_EQ(command_mode_mask({"torque", "voltage", "safe"}), 0x7U);
  EXPECT_EQ(command_mode_mask({"voltage"}), 1U << ev4wd_MODE_VOLTAGE);
  EXPECT_EQ(command_mode_mask({}), 0U);
  EXPECT_THROW(static_cast<void>(command_mode_mask({"current"})), std::invalid_argument);
}

}  // namespace
}  // namespace ev4wd::svc

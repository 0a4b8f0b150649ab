// The allocator's loop budget bookkeeping (the hops from a state taken to the commands written, solve_to_command once
// per solve, allocator_to_solve only after a first state) and its options (defaults, refused values).
#include <gtest/gtest.h>

#include "allocator/budget.hpp"
#include "allocator/options.hpp"

namespace ev4wd::svc {
namespace {

TEST(AllocatorBudget, TheHopsRunFromTheStateTakenToTheCommandsWritten) {
  AllocatorBudget b;
  b.solved(1'000'000, 1'300'000);
  EXPECT_EQ(b.allocator_to_solve.count(), 0U) << "no WheelState taken yet";
  EXPECT_EQ(b.solve.count(), 1U);
  EXPECT_DOUBLE_EQ(b.solve.max_us(), 300.0);
  b.commands_written(1'350'000, 1'400'000);
  EXPECT_DOUBLE_EQ(b.solve_to_command.max_us(), 50.0);
  EXPECT_DOUBLE_EQ(b.command_write.max_us(), 50.0);
  b.commands_written(2'000'000, 2'010'000);  // a tick without inputs: no solve before these commands
  EXPECT_EQ(b.solve_to_command.count(), 1U);
  EXPECT_EQ(b.command_write.count(), 2U);
  b.state_taken(2'900'000, 3'000'000);
  EXPECT_DOUBLE_EQ(b.state_to_allocator.max_us(), 100.0);
  b.solved(3'200'000, 3'250'000);
  EXPECT_EQ(b.allocator_to_solve.count(), 1U);
  EXPECT_DOUBLE_EQ(b.allocator_to_solve.max_us(), 200.0);
}

TEST(AllocatorOptions, DefaultsAndRefusedValues) {
  {
    CLI::App app;
    AllocatorOptions a;
    add_allocator_options(app, a);
    app.parse("", false);
    EXPECT_EQ(a.policy, "mz-first");
    EXPECT_EQ(a.wake, "timer");
    EXPECT_EQ(a.input_wait_us, 400.0);
    EXPECT_FALSE(a.list);
  }
  {
    CLI::App app;
    AllocatorOptions a;
    add_allocator_options(app, a);
    app.parse("--input-wait-us 300 --wake states", false);
    EXPECT_EQ(a.wake, "states");
    EXPECT_EQ(a.input_wait_us, 300.0);
  }
  {
    CLI::App app;
    AllocatorOptions a;
    add_allocator_options(app, a);
    EXPECT_THROW(app.parse("--wake sometimes", false), CLI::ValidationError);
  }
  {
    CLI::App app;
    AllocatorOptions a;
    add_allocator_options(app, a);
    EXPECT_THROW(app.parse("--degraded-policy yaw-last", false), CLI::ValidationError);
  }
}

}  // namespace
}  // namespace ev4wd::svc

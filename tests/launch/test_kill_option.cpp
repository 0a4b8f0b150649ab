// --kill-wheel W@T: the wheel by name, the time in seconds; anything else refused with the expected form.
#include <gtest/gtest.h>

#include <stdexcept>

#include "launch/run.hpp"

namespace {

using ev4wd::launch::parse_kill;

TEST(LaunchKillOption, NamesTheWheelAndTheTime) {
  const auto k = parse_kill("rl@2.5");
  EXPECT_EQ(k.wheel, 2U);
  EXPECT_DOUBLE_EQ(k.at_s, 2.5);
  EXPECT_FALSE(k.done);
  EXPECT_EQ(parse_kill("fl@0").wheel, 0U);
  EXPECT_EQ(parse_kill("rr@1e-3").wheel, 3U);
}

TEST(LaunchKillOption, RefusesAnythingElseWithTheExpectedForm) {
  for (const char* bad : {"rl", "rl@", "xx@1.0", "rl@-1", "rl@1.0s", "@1.0", "rl@nan"}) {
    try {
      static_cast<void>(parse_kill(bad));
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("WHEEL@SECONDS"), std::string::npos) << e.what();
    }
  }
}

}  // namespace

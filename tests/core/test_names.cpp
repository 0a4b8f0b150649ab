// An enum's names as one table (core/names.hpp): every value to its name and back, a value or a name the table does
// not hold is none of them; usable at compile time.
#include "core/names.hpp"

#include <gtest/gtest.h>

namespace ev4wd {
namespace {

enum class Colour { kRed, kGreen, kBlue, kUnnamed };

constexpr std::array<NamedValue<Colour>, 3> kColours{
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}}};

static_assert(name_of(kColours, Colour::kGreen) == "green");
static_assert(parse_name(kColours, "blue") == Colour::kBlue);

TEST(Names, EveryValueHasItsNameAndTheNameGivesItBack) {
  for (const auto& [value, name] : kColours) {
    EXPECT_EQ(name_of(kColours, value), name);
    EXPECT_EQ(parse_name(kColours, name), value);
  }
}

TEST(Names, AValueOrANameOutsideTheTableIsNone) {
  EXPECT_EQ(name_of(kColours, Colour::kUnnamed), "");
  EXPECT_EQ(name_of(kColours, Colour::kUnnamed, "colour?"), "colour?");
  EXPECT_FALSE(parse_name(kColours, "Red").has_value()) << "names are exact";
  EXPECT_FALSE(parse_name(kColours, "").has_value());
}

}  // namespace
}  // namespace ev4wd

// Strategy options (--option KEY=VALUE): every registered strategy refuses a key it does not know, naming itself,
// the key and the keys it knows; the keys it knows are accepted.
#include <gtest/gtest.h>

#include <map>
#include <stdexcept>
#include <string>

#include "alloc/strategy.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

std::string refusal(const std::string& strategy, const std::map<std::string, double>& options) {
  try {
    (void)make_strategy(strategy, StrategyContext{vehicle_b(), 1e-3, {}, options});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(StrategyOptions, EveryStrategyRefusesAnUnknownKeyNamingItselfTheKeyAndWhatItKnows) {
  for (const std::string& name : strategy_names()) {
    const std::string what = refusal(name, {{"foo", 1.0}});
    ASSERT_FALSE(what.empty()) << name << " accepted --option foo=1";
    EXPECT_NE(what.find("strategy '" + name + "'"), std::string::npos) << what;
    EXPECT_NE(what.find("'foo'"), std::string::npos) << what;
    EXPECT_NE(what.find("known: "), std::string::npos) << what;
  }
}

TEST(StrategyOptions, AnotherStrategysKeyIsUnknownToo) {
  EXPECT_NE(refusal("even", {{"mpc.horizon", 6.0}}).find("strategy 'even'"), std::string::npos);
  EXPECT_NE(refusal("twuo", {{"mpca.kmax", 4.0}}).find("'mpca.kmax'"), std::string::npos);
  EXPECT_NE(refusal("mpc-motor", {{"mpca.kmax", 4.0}}).find("known: mpc.horizon,"), std::string::npos);
  EXPECT_NE(refusal("mpca-slip", {{"mpc.horizon", 6.0}}).find("known: mpca.kmax,"), std::string::npos);
}

TEST(StrategyOptions, StrategiesWithoutOptionsSayTheyKnowNone) {
  for (const char* name : {"even", "static-qp", "twuo", "map-opt"}) {
    EXPECT_NE(refusal(name, {{"foo", 1.0}}).find("(known: none)"), std::string::npos) << name;
  }
}

TEST(StrategyOptions, KnownKeysAreAccepted) {
  EXPECT_EQ(refusal("mpc-motor", {{"mpc.horizon", 6.0}}), "");
  EXPECT_EQ(refusal("mpca-slip", {{"mpca.kmax", 4.0}}), "");
  EXPECT_EQ(refusal("even", {}), "");
}

}  // namespace
}  // namespace ev4wd

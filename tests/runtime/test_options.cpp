// The common service options: --duration and --domain are refused at parse time when out of range, with a message
// naming the option that is short (no 300-digit bound).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "runtime/options.hpp"

namespace ev4wd::svc {
namespace {

constexpr std::size_t kShortMessage = 120;

/// The parse error for `args`, empty if they were accepted.
std::string parse_error(const std::string& args, ServiceOptions& o) {
  CLI::App app{"test"};
  add_common_options(app, o);
  try {
    app.parse(args, false);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return {};
}

std::string parse_error(const std::string& args) {
  ServiceOptions o;
  return parse_error(args, o);
}

TEST(ServiceOptions, DurationMustBeFiniteAndNotNegative) {
  for (const char* bad : {"-1", "inf", "nan", "-inf", "1e999", "five", "3s"}) {
    const std::string what = parse_error(std::string("--duration ") + bad);
    ASSERT_FALSE(what.empty()) << "--duration " << bad << " accepted";
    EXPECT_NE(what.find("--duration"), std::string::npos) << what;
    EXPECT_LT(what.size(), kShortMessage) << what;
  }
  ServiceOptions o;
  EXPECT_EQ(parse_error("--duration 2.5", o), "");
  EXPECT_DOUBLE_EQ(o.duration_s, 2.5);
  EXPECT_EQ(parse_error("--duration 0"), "");
}

TEST(ServiceOptions, DomainIdMustBeOneCycloneAccepts) {
  for (const char* bad : {"-1", "233", "1000", "x"}) {
    const std::string what = parse_error(std::string("--domain ") + bad);
    ASSERT_FALSE(what.empty()) << "--domain " << bad << " accepted";
    EXPECT_NE(what.find("--domain"), std::string::npos) << what;
    EXPECT_LT(what.size(), kShortMessage) << what;
  }
  ServiceOptions o;
  EXPECT_EQ(parse_error("--domain 232", o), "");
  EXPECT_EQ(o.domain_id, 232);
  EXPECT_EQ(parse_error("--domain 0"), "");
}

TEST(ServiceOptions, CheckDomainIdNamesTheIdAndTheRange) {
  EXPECT_NO_THROW(check_domain_id(0));
  EXPECT_NO_THROW(check_domain_id(kMaxDomainId));
  try {
    check_domain_id(kMaxDomainId + 1);
    FAIL() << "domain 233 accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("233"), std::string::npos) << what;
    EXPECT_NE(what.find("0..232"), std::string::npos) << what;
  }
  EXPECT_THROW(check_domain_id(-1), std::invalid_argument);
}

}  // namespace
}  // namespace ev4wd::svc

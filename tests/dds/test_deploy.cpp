// The deployment configuration: with deploy/cyclonedds/single-host.xml (no multicast, unicast to 127.0.0.1)
// more than the default 9 participants per host start and discover each other.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "dds/all.hpp"
#include "test_domain.hpp"

namespace ev4wd::dds {
namespace {

using namespace std::chrono_literals;

constexpr int kHelpers = 20;  // + this process: 21 participants, more than the default limit of 9

TEST(DdsDeployment, SingleHostConfigLetsTwentyOneParticipantsMeet) {
  // Set before this process creates its first participant; the helpers inherit it.
  const std::string uri = std::string("file://") + EV4WD_DEPLOY_CYCLONEDDS_DIR + "/single-host.xml";
  ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);
  const dds_domainid_t domain = testing::private_domain();

  Participant participant(domain);
  Topic<ev4wd_WheelState> topic(participant, Clock::kLockstep);
  Reader<ev4wd_WheelState> reader(participant, topic);
  WriterMonitor monitor(reader);

  std::vector<std::unique_ptr<testing::ChildProcess>> helpers;
  for (int i = 0; i < kHelpers; ++i) {
    helpers.push_back(std::make_unique<testing::ChildProcess>(
        std::vector<std::string>{EV4WD_DDS_TEST_PUBLISHER, std::to_string(domain), std::to_string(i % 4), "30"}));
    ASSERT_TRUE(helpers.back()->started());
  }
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (monitor.alive_count() < static_cast<std::size_t>(kHelpers) && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(monitor.alive_count(), static_cast<std::size_t>(kHelpers));
  for (auto& h : helpers) {
    h->signal(SIGTERM);
  }
  for (auto& h : helpers) {
    EXPECT_TRUE(h->wait_for(5s).has_value());
  }
}

}  // namespace
}  // namespace ev4wd::dds

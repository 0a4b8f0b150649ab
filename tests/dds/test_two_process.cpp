// Two processes: the test starts a publisher (fork/exec), reads from it, and checks that the liveliness API
// reports it lost after SIGKILL, and that a SIGTERM'd publisher deletes its entities (we see it leave).
// Bounds are generous: these are behaviour tests, not timing benchmarks.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "child_process.hpp"
#include "dds/all.hpp"
#include "test_domain.hpp"

namespace ev4wd::dds {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;

constexpr auto kDiscoveryBound = 10s;  // start-up and discovery of the helper
constexpr auto kLossBound = 2s;        // lease is 50 ms; 2 s is a generous bound, not a measurement

template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds bound) {
  const auto end = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) {
      return true;
    }
    std::this_thread::sleep_for(1ms);
  }
  return pred();
}

struct Subscriber {
  Participant participant{testing::private_domain()};
  Topic<ev4wd_WheelState> topic{participant, Clock::kLockstep};
  Reader<ev4wd_WheelState> reader{participant, topic};
  WriterMonitor monitor{reader};

  bool received_from(unsigned short wheel) {
    ev4wd_WheelState s{};
    bool got = false;
    while (reader.take_one(s) == 1) {
      got = got || s.wheel == wheel;
    }
    return got;
  }
};

ChildProcess start_publisher(unsigned short wheel) {
  return ChildProcess(
      {EV4WD_DDS_TEST_PUBLISHER, std::to_string(testing::private_domain()), std::to_string(wheel), "30"});
}

TEST(DdsTwoProcess, KilledWheelIsReportedLostByTheLivelinessApi) {
  Subscriber sub;
  ChildProcess pub = start_publisher(2);
  ASSERT_TRUE(pub.started());
  ASSERT_TRUE(eventually([&] { return sub.received_from(2); }, kDiscoveryBound)) << "no sample from the helper";
  ASSERT_TRUE(eventually([&] { return sub.monitor.is_alive("wheel=rl"); }, kDiscoveryBound));
  const std::array<std::string_view, 4> wheels{"wheel=fl", "wheel=fr", "wheel=rl", "wheel=rr"};
  EXPECT_EQ(sub.monitor.alive_mask(wheels), 0b0100U);

  pub.signal(SIGKILL);
  ASSERT_TRUE(pub.wait_for(5s).has_value());
  EXPECT_TRUE(eventually([&] { return !sub.monitor.is_alive("wheel=rl"); }, kLossBound))
      << "a SIGKILL'd writer must be reported lost within about one liveliness lease";
  EXPECT_EQ(sub.monitor.alive_mask(wheels), 0U);
}

TEST(DdsTwoProcess, OnlyTheKilledWheelIsLostTheOthersStayAlive) {
  Subscriber sub;
  ChildProcess front_left = start_publisher(0);
  ChildProcess rear_right = start_publisher(3);
  ASSERT_TRUE(front_left.started() && rear_right.started());
  const std::array<std::string_view, 4> wheels{"wheel=fl", "wheel=fr", "wheel=rl", "wheel=rr"};
  ASSERT_TRUE(eventually([&] { return sub.monitor.alive_mask(wheels) == 0b1001U; }, kDiscoveryBound))
      << "mask " << sub.monitor.alive_mask(wheels);

  front_left.signal(SIGKILL);
  ASSERT_TRUE(front_left.wait_for(5s).has_value());
  EXPECT_TRUE(eventually([&] { return sub.monitor.alive_mask(wheels) == 0b1000U; }, kLossBound))
      << "mask " << sub.monitor.alive_mask(wheels);
  // The survivor keeps publishing and stays alive well past a lease.
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(sub.monitor.is_alive("wheel=rr"));
  EXPECT_TRUE(sub.received_from(3));
  std::array<WriterInfo, WriterMonitor::kMaxWriters> table{};
  const std::size_t n = sub.monitor.snapshot(table);
  EXPECT_GE(n, 2U);
}

TEST(DdsTwoProcess, MonitorInstalledAfterTheMatchStillSeesTheKill) {
  // A service whose reader matched the wheel before its WriterMonitor was installed (it started after the wheels).
  Participant participant{testing::private_domain()};
  Topic<ev4wd_WheelState> topic{participant, Clock::kLockstep};
  Reader<ev4wd_WheelState> reader{participant, topic};
  ChildProcess pub = start_publisher(2);
  ASSERT_TRUE(pub.started());
  ASSERT_TRUE(eventually(
      [&] {
        ev4wd_WheelState s{};
        return reader.take_one(s) == 1;
      },
      kDiscoveryBound))
      << "no sample from the helper";
  std::this_thread::sleep_for(100ms);  // liveliness and match statuses have changed, unread, before the monitor
  const WriterMonitor monitor{reader};
  ASSERT_TRUE(monitor.is_alive("wheel=rl")) << "seeded from the matches at installation";

  pub.signal(SIGKILL);
  ASSERT_TRUE(pub.wait_for(5s).has_value());
  EXPECT_TRUE(eventually([&] { return !monitor.is_alive("wheel=rl"); }, kLossBound))
      << "the lease expiry must reach a monitor installed after the match";
}

TEST(DdsTwoProcess, SigtermedWheelDeletesItsEntitiesAndLeaves) {
  Subscriber sub;
  ChildProcess pub = start_publisher(1);
  ASSERT_TRUE(pub.started());
  ASSERT_TRUE(eventually([&] { return sub.received_from(1); }, kDiscoveryBound));
  ASSERT_GE(sub.reader.matched_writers(), 1);

  pub.signal(SIGTERM);
  const auto status = pub.wait_for(5s);
  ASSERT_TRUE(status.has_value()) << "helper did not exit on SIGTERM";
  EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0);
  // Deleted entities are announced: unmatched at once, not after the 10 s participant lease.
  EXPECT_TRUE(eventually([&] { return sub.reader.matched_writers() == 0; }, kLossBound));
  EXPECT_FALSE(sub.monitor.is_alive("wheel=fr"));
}

}  // namespace
}  // namespace ev4wd::dds

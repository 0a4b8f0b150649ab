// merge_realtime_reports: the four wheels' hops become one histogram of all their samples (not a statistic of
// statistics), the hops come out in loop order, each service keeps its scheduling, resources and wake-up lateness.
#include "rt/loop_budget.hpp"

#include <gtest/gtest.h>

#include "rt/latency_histogram.hpp"
#include "rt/own_stall.hpp"

namespace {

using ev4wd::rt::LatencyHistogram;

nlohmann::json report(const std::string& service, const std::map<std::string, LatencyHistogram>& hops,
                      std::uint64_t incomplete = 0) {
  nlohmann::json j;
  j["service"] = service;
  j["scheduling"] = {{"asked", {{"policy", "SCHED_FIFO"}, {"priority", 50}}},
                     {"granted", {{"policy", "SCHED_OTHER"}, {"priority", 0}}}};
  j["resources"] = {{"loop", {{"minor_faults", 3}}}};
  j["loop_budget"] = nlohmann::json::object();
  for (const auto& [name, h] : hops) {
    j["loop_budget"][name] = to_json(h, /*buckets=*/true);
  }
  j["counts"] = {{"allocator_incomplete_ticks", incomplete}};
  return j;
}

TEST(LoopBudget, AHopMeasuredByEveryWheelIsOneHistogramOfAllTheirSamples) {
  // Wheel fl: 150 samples at 100 us and one at 900; wheel fr: 50 at 500 us. The union's p50 is 100 us, its p99
  // 500 and its max 900; the worst wheel's p50 (a statistic of statistics) would be 500.
  LatencyHistogram fl;
  LatencyHistogram fr;
  for (int i = 0; i < 150; ++i) {
    fl.add_us(100.0);
  }
  fl.add_us(900.0);
  for (int i = 0; i < 50; ++i) {
    fr.add_us(500.0);
  }
  const nlohmann::json m =
      ev4wd::rt::merge_realtime_reports({report("wheel-fl", {{"command_to_wheel", fl}, {"wake_late", fl}}),
                                         report("wheel-fr", {{"command_to_wheel", fr}})});
  const nlohmann::json& h = m["loop_budget"]["hops"]["command_to_wheel"];
  EXPECT_EQ(h["n"], 201);
  EXPECT_EQ(h["p50"], 100.0);
  EXPECT_EQ(h["p99"], 500.0);
  EXPECT_EQ(h["max"], 900.0);
  EXPECT_EQ(h["measured_by"], "wheels");
  EXPECT_EQ(m["loop_budget"]["wake_late"]["wheel-fl"]["n"], 151);
  EXPECT_FALSE(m["loop_budget"]["wake_late"].contains("wheel-fr"));
  EXPECT_EQ(m["scheduling"]["wheel-fr"]["granted"]["policy"], "SCHED_OTHER");
  EXPECT_EQ(m["resources"]["wheel-fl"]["loop"]["minor_faults"], 3);
}

TEST(LoopBudget, HopsComeInLoopOrderAndCountsAddUp) {
  LatencyHistogram h;
  h.add_us(10.0);
  const nlohmann::json m = ev4wd::rt::merge_realtime_reports(
      {report("wheel-fl", {{"state_to_apply", h}, {"command_to_wheel", h}}),
       report("allocator", {{"solve", h}, {"state_to_allocator", h}, {"allocator_wait", h}}, 7)});
  const std::vector<std::string> order = m["loop_budget"]["order"];
  EXPECT_EQ(order, (std::vector<std::string>{"state_to_allocator", "solve", "command_to_wheel", "state_to_apply"}));
  EXPECT_EQ(m["loop_budget"]["allocator_wait"]["n"], 1);
  EXPECT_FALSE(m["loop_budget"]["hops"].contains("allocator_wait"));
  EXPECT_EQ(m["loop_budget"]["counts"]["allocator_incomplete_ticks"], 7);
}

TEST(LoopBudget, EachServiceKeepsItsOwnStalls) {
  LatencyHistogram h;
  ev4wd::rt::OwnStallTracker t;
  t.tick(0, 0, 0);
  t.tick(1, 1'000'000, 151'000'000);  // a 151 ms gap
  nlohmann::json allocator = report("allocator", {{"solve", h}});
  allocator["own_stalls"] = t.json();
  const nlohmann::json m = ev4wd::rt::merge_realtime_reports({allocator, report("plant", {{"wake_late", h}})});
  ASSERT_TRUE(m["own_stalls"].contains("allocator"));
  EXPECT_EQ(m["own_stalls"]["allocator"]["count"], 1);
  EXPECT_DOUBLE_EQ(m["own_stalls"]["allocator"]["longest_ms"].get<double>(), 151.0);
  EXPECT_FALSE(m["own_stalls"].contains("plant")) << "a report without a tracker (an older service) has none";
}

TEST(LoopBudget, NoReportsGiveAnEmptyBudget) {
  const nlohmann::json m = ev4wd::rt::merge_realtime_reports({});
  EXPECT_TRUE(m["loop_budget"]["hops"].empty());
  EXPECT_TRUE(m["scheduling"].empty());
}

}  // namespace

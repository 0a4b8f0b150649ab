// The recorder's intake (recorder/record_intake.hpp) without DDS: what feed() does with a valid sample, an invalid
// one and a WheelState whose writer does not speak for its wheel; the assembler's settings; the readers' QoS.
#include "recorder/record_intake.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace ev4wd::svc {
namespace {

RecordAssemblerConfig two_steps() {
  RecordAssemblerConfig c;
  c.steps = 2;
  return c;
}

TEST(RecordIntake, AValidSampleIsAddedAndAnInvalidOneRejected) {
  std::vector<std::uint64_t> emitted;
  RecordAssembler a(two_steps(), [&](const StepRecord& r, bool /*complete*/) { emitted.push_back(r.step); });
  a.set_live_mask(0xFU);
  ev4wd_VehicleState v{};
  v.step = 0;
  v.vx_m_s = 20.0;
  feed(a, v);
  EXPECT_EQ(a.samples_received(), 1U);
  v.vx_m_s = std::numeric_limits<double>::quiet_NaN();
  feed(a, v);
  EXPECT_EQ(a.samples_received(), 2U);
  const nlohmann::json r = a.recorder_json();
  EXPECT_EQ(r["samples_rejected"].get<std::uint64_t>(), 1U) << r.dump();
  EXPECT_TRUE(emitted.empty()) << "step 0 still lacks its other parts";
}

TEST(RecordIntake, AWheelStateCountsOnlyFromAWriterThatSpeaksForItsWheel) {
  RecordAssembler a(two_steps());
  a.set_live_mask(0xFU);
  ev4wd_WheelState s{};
  s.wheel = 1;
  s.step = 1;
  int asked = 0;
  feed(a, s, 42, [&] {
    ++asked;
    return false;
  });
  EXPECT_EQ(asked, 1);
  EXPECT_EQ(a.recorder_json()["samples_rejected"].get<std::uint64_t>(), 1U);
  feed(a, s, 42, [&] {
    ++asked;
    return true;
  });
  EXPECT_EQ(a.recorder_json()["samples_rejected"].get<std::uint64_t>(), 1U) << "taken";
  s.wheel = 9;  // out of range: invalid, its writer never asked
  feed(a, s, 42, [&] {
    ++asked;
    return true;
  });
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(a.recorder_json()["samples_rejected"].get<std::uint64_t>(), 2U);
  EXPECT_EQ(a.samples_received(), 3U);
}

TEST(RecordIntake, RealTimeLoosensOnlyTheBalanceTolerance) {
  SimConfig cfg;
  cfg.maneuver.duration_s = 0.5;
  cfg.maneuver.mu = 0.3;
  cfg.ts_s = 1e-3;
  const RecordAssemblerConfig lockstep = assembler_config(cfg, false);
  const RecordAssemblerConfig realtime = assembler_config(cfg, true);
  EXPECT_EQ(lockstep.steps, steps_total(cfg));
  EXPECT_EQ(lockstep.ts_s, 1e-3);
  EXPECT_EQ(lockstep.mu, 0.3);
  EXPECT_EQ(lockstep.balance_tolerance, RecordAssemblerConfig{}.balance_tolerance) << "ev4wd-sim's";
  EXPECT_EQ(realtime.balance_tolerance, kRealtimeBalanceTolerance);
  EXPECT_EQ(realtime.steps, lockstep.steps);
}

TEST(RecordIntake, TheReadersKeepEverySampleAndMatchEveryWriter) {
  const dds::QosSpec q = keep_all(dds::TopicKind::kWheelState, dds::Clock::kRealtime);
  EXPECT_EQ(q.history_depth, 0) << "KEEP_ALL";
  EXPECT_EQ(q.deadline_ns, DDS_INFINITY);
  EXPECT_EQ(q.liveliness_lease_ns, DDS_INFINITY);
}

}  // namespace
}  // namespace ev4wd::svc

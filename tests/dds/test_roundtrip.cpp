// Every topic type goes through a writer and a reader in one process, field for field.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "dds/all.hpp"
#include "test_domain.hpp"

namespace ev4wd::dds {
namespace {

constexpr dds_duration_t kWaitTimeout_ns = DDS_SECS(5);

// Samples start zeroed (padding included); each test compares field by field.
template <typename T>
T zeroed() {
  T s;
  std::memset(&s, 0, sizeof(T));
  return s;
}

template <typename T>
void round_trip(T sent, bool (*equal)(const T&, const T&)) {
  Participant participant(testing::private_domain());
  Topic<T> topic(participant, Clock::kLockstep);
  Reader<T> reader(participant, topic);
  Writer<T> writer(participant, topic, "wheel=rr");  // WheelState: a writer names its wheel (its partition, qos.hpp)
  WaitSet waitset(participant);
  ReadCondition cond(reader, DDS_ANY_STATE);
  waitset.attach(cond, 1);

  ASSERT_GE(writer.write(sent), 0);
  std::array<dds_attach_t, 1> triggered{};
  ASSERT_GT(waitset.wait(triggered, kWaitTimeout_ns), 0) << "no sample within 5 s";
  EXPECT_EQ(triggered[0], 1);
  T received = zeroed<T>();
  dds_sample_info_t info{};
  ASSERT_EQ(reader.take_one(received, &info), 1);
  EXPECT_TRUE(info.valid_data);
  EXPECT_TRUE(equal(sent, received));
  EXPECT_EQ(reader.take_one(received), 0) << "exactly one sample was written";
}

TEST(DdsRoundTrip, WheelCommandArrivesFieldForField) {
  ev4wd_WheelCommand s = zeroed<ev4wd_WheelCommand>();
  s.wheel = 2;
  s.step = 123456789012ULL;
  s.stamp_ns = -42;
  s.mode = ev4wd_MODE_VOLTAGE;
  s.torque_nm = 101.5;
  s.u_d_v = -12.25;
  s.u_q_v = 250.0;
  round_trip<ev4wd_WheelCommand>(s, [](const auto& a, const auto& b) {
    return a.wheel == b.wheel && a.step == b.step && a.stamp_ns == b.stamp_ns && a.mode == b.mode &&
           a.torque_nm == b.torque_nm && a.u_d_v == b.u_d_v && a.u_q_v == b.u_q_v;
  });
}

TEST(DdsRoundTrip, WheelStateArrivesFieldForField) {
  ev4wd_WheelState s = zeroed<ev4wd_WheelState>();
  s.wheel = 3;
  s.step = 7;
  s.stamp_ns = 99;
  s.i_d_a = -1.5;
  s.i_q_a = 2.5;
  s.i_dt_a = -1.25;
  s.i_qt_a = 2.25;
  s.torque_nm = 150.0;
  s.omega_m_rad_s = 300.5;
  s.p_in_w = 45000.0;
  s.p_copper_w = 500.0;
  s.p_iron_w = 120.0;
  s.p_series_w = 3.5;
  s.torque_max_nm = 200.0;
  s.torque_min_nm = -200.0;
  s.health = 0x5;
  s.rejected_commands = 11;
  round_trip<ev4wd_WheelState>(s, [](const auto& a, const auto& b) {
    return a.wheel == b.wheel && a.step == b.step && a.stamp_ns == b.stamp_ns && a.i_d_a == b.i_d_a &&
           a.i_q_a == b.i_q_a && a.i_dt_a == b.i_dt_a && a.i_qt_a == b.i_qt_a && a.torque_nm == b.torque_nm &&
           a.omega_m_rad_s == b.omega_m_rad_s && a.p_in_w == b.p_in_w && a.p_copper_w == b.p_copper_w &&
           a.p_iron_w == b.p_iron_w && a.p_series_w == b.p_series_w && a.torque_max_nm == b.torque_max_nm &&
           a.torque_min_nm == b.torque_min_nm && a.health == b.health && a.rejected_commands == b.rejected_commands;
  });
}

TEST(DdsRoundTrip, VehicleStateArrivesFieldForField) {
  ev4wd_VehicleState s = zeroed<ev4wd_VehicleState>();
  s.step = 5;
  s.stamp_ns = 6;
  s.t_s = 0.005;
  s.x_m = 1.0;
  s.y_m = 2.0;
  s.yaw_rad = 0.1;
  s.vx_m_s = 20.0;
  s.vy_m_s = 0.2;
  s.yaw_rate_rad_s = 0.3;
  s.ax_m_s2 = 1.5;
  s.ay_m_s2 = -0.5;
  s.steer_rad = 0.05;
  for (int i = 0; i < 4; ++i) {
    const double d = static_cast<double>(i);
    s.omega_rad_s[i] = 60.0 + d;
    s.fz_n[i] = 4000.0 + d;
    s.fx_n[i] = 100.0 + d;
    s.fy_n[i] = -50.0 - d;
    s.slip_ratio[i] = 0.01 * d;
    s.slip_angle_rad[i] = -0.02 * d;
  }
  round_trip<ev4wd_VehicleState>(s, [](const auto& a, const auto& b) {
    bool eq = a.step == b.step && a.stamp_ns == b.stamp_ns && a.t_s == b.t_s && a.x_m == b.x_m && a.y_m == b.y_m &&
              a.yaw_rad == b.yaw_rad && a.vx_m_s == b.vx_m_s && a.vy_m_s == b.vy_m_s &&
              a.yaw_rate_rad_s == b.yaw_rate_rad_s && a.ax_m_s2 == b.ax_m_s2 && a.ay_m_s2 == b.ay_m_s2 &&
              a.steer_rad == b.steer_rad;
    for (int i = 0; i < 4; ++i) {
      eq = eq && a.omega_rad_s[i] == b.omega_rad_s[i] && a.fz_n[i] == b.fz_n[i] && a.fx_n[i] == b.fx_n[i] &&
           a.fy_n[i] == b.fy_n[i] && a.slip_ratio[i] == b.slip_ratio[i] && a.slip_angle_rad[i] == b.slip_angle_rad[i];
    }
    return eq;
  });
}

TEST(DdsRoundTrip, MotionDemandArrivesFieldForField) {
  ev4wd_MotionDemand s = zeroed<ev4wd_MotionDemand>();
  s.step = 8;
  s.stamp_ns = 9;
  s.fx_total_n = 2500.0;
  s.mz_nm = -300.0;
  s.vx_ref_m_s = 22.2;
  s.yaw_rate_ref_rad_s = 0.15;
  s.steer_rad = 0.02;
  s.finished = true;
  round_trip<ev4wd_MotionDemand>(s, [](const auto& a, const auto& b) {
    return a.step == b.step && a.stamp_ns == b.stamp_ns && a.fx_total_n == b.fx_total_n && a.mz_nm == b.mz_nm &&
           a.vx_ref_m_s == b.vx_ref_m_s && a.yaw_rate_ref_rad_s == b.yaw_rate_ref_rad_s && a.steer_rad == b.steer_rad &&
           a.finished == b.finished;
  });
}

TEST(DdsRoundTrip, AllocatorStatusArrivesFieldForField) {
  ev4wd_AllocatorStatus s = zeroed<ev4wd_AllocatorStatus>();
  s.step = 10;
  s.stamp_ns = 11;
  s.status = 3;
  s.solve_time_us = 87.5;
  s.iterations = 12;
  s.fx_unallocated_n = 1.5;
  s.mz_unallocated_nm = -2.5;
  s.wheels_alive_mask = 0xb;
  s.rejected_inputs = 1;
  s.deadline_misses = 2;
  s.loop_latency_us = 33.0;
  round_trip<ev4wd_AllocatorStatus>(s, [](const auto& a, const auto& b) {
    return a.step == b.step && a.stamp_ns == b.stamp_ns && a.status == b.status && a.solve_time_us == b.solve_time_us &&
           a.iterations == b.iterations && a.fx_unallocated_n == b.fx_unallocated_n &&
           a.mz_unallocated_nm == b.mz_unallocated_nm && a.wheels_alive_mask == b.wheels_alive_mask &&
           a.rejected_inputs == b.rejected_inputs && a.deadline_misses == b.deadline_misses &&
           a.loop_latency_us == b.loop_latency_us;
  });
}

TEST(DdsRoundTrip, RunControlArrivesFieldForField) {
  ev4wd_RunControl s = zeroed<ev4wd_RunControl>();
  s.run_id = 77;
  s.stamp_ns = 12;
  s.command = ev4wd_RUN_START;
  s.clock = ev4wd_REALTIME_CLOCK;
  s.first_step = 0;
  s.last_step = 194999;
  s.dt_s = 0.001;
  round_trip<ev4wd_RunControl>(s, [](const auto& a, const auto& b) {
    return a.run_id == b.run_id && a.stamp_ns == b.stamp_ns && a.command == b.command && a.clock == b.clock &&
           a.first_step == b.first_step && a.last_step == b.last_step && a.dt_s == b.dt_s;
  });
}

TEST(DdsRoundTrip, ServiceStatusArrivesFieldForField) {
  ev4wd_ServiceStatus s = zeroed<ev4wd_ServiceStatus>();
  s.role = ev4wd_ROLE_WHEEL;
  s.index = 2;
  s.run_id = 77;
  s.stamp_ns = 13;
  s.state = ev4wd_SERVICE_READY;
  s.last_step_done = 41;
  s.fault_code = 0;
  round_trip<ev4wd_ServiceStatus>(s, [](const auto& a, const auto& b) {
    return a.role == b.role && a.index == b.index && a.run_id == b.run_id && a.stamp_ns == b.stamp_ns &&
           a.state == b.state && a.last_step_done == b.last_step_done && a.fault_code == b.fault_code;
  });
}

TEST(DdsRoundTrip, KeepLastOneKeepsOnlyTheNewestSamplePerWheel) {
  Participant participant(testing::private_domain());
  Topic<ev4wd_WheelCommand> topic(participant, Clock::kLockstep);
  Reader<ev4wd_WheelCommand> reader(participant, topic);
  Writer<ev4wd_WheelCommand> writer(participant, topic);
  ev4wd_WheelCommand c = zeroed<ev4wd_WheelCommand>();
  for (unsigned short wheel = 0; wheel < 2; ++wheel) {
    for (unsigned long long step = 1; step <= 3; ++step) {
      c.wheel = wheel;
      c.step = step;
      ASSERT_GE(writer.write(c), 0);
    }
  }
  std::array<ev4wd_WheelCommand, 8> samples{};
  std::array<dds_sample_info_t, 8> infos{};
  const dds_return_t n = reader.take(samples, infos);  // local delivery is synchronous
  ASSERT_EQ(n, 2) << "one sample per instance (wheel)";
  for (dds_return_t i = 0; i < n; ++i) {
    EXPECT_EQ(samples[static_cast<std::size_t>(i)].step, 3U);
  }
}

TEST(DdsErrors, SetupFailureThrowsWithTheReturnCodeName) {
  try {
    Participant bad(static_cast<dds_domainid_t>(DDS_DOMAIN_DEFAULT - 1));  // 0xfffffffe: not a valid id
    FAIL() << "expected DdsError";
  } catch (const DdsError& e) {
    EXPECT_LT(e.code(), 0);
    EXPECT_NE(std::string(e.what()).find("dds_create_participant"), std::string::npos);
  }
}

TEST(DdsMatching, StartBarriersCountReliablePeersNotBestEffortObservers) {
  Participant participant(testing::private_domain());
  Topic<ev4wd_VehicleState> topic(participant, Clock::kLockstep);
  Writer<ev4wd_VehicleState> writer(participant, topic);
  QosSpec observer = topic.spec();
  observer.reliable = false;  // as ev4wd-spy reads the per-step topics
  Reader<ev4wd_VehicleState> spy(participant, topic, observer);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (writer.matched_readers() < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(writer.matched_readers(), 1);
  EXPECT_EQ(writer.matched_peer_readers(), 0) << "a best-effort observer is not a peer";
  Reader<ev4wd_VehicleState> peer(participant, topic);  // reliable, as every service reads
  while (writer.matched_readers() < 2 && std::chrono::steady_clock::now() < until + std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(writer.matched_readers(), 2);
  EXPECT_EQ(writer.matched_peer_readers(), 1);
}

}  // namespace
}  // namespace ev4wd::dds

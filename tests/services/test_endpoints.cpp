// The services' DDS endpoint bundles in one process, each service on a participant of its own on a private domain:
// the allocator's (allocator/endpoints.hpp), a wheel process's hosting four wheels (wheelhost/wheel_endpoints.hpp)
// and the recorder's intake (recorder/record_intake.hpp), with the plant's and motion's endpoints made by hand. Before
// discovery each says what it lacks; then they match one another; a command the allocator writes reaches its wheel's
// reader as the allocator's, and a sample the plant writes reaches the recorder's assembler. No process started.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "allocator/endpoints.hpp"
#include "process.hpp"
#include "recorder/record_intake.hpp"
#include "wheelhost/wheel_endpoints.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;

/// Polls `ok` every 10 ms for up to `bound`.
template <typename F>
bool eventually(F ok, std::chrono::seconds bound = std::chrono::seconds(20)) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (!ok()) {
    if (std::chrono::steady_clock::now() > until) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

TEST(Endpoints, TheServicesBundlesMatchOneAnotherAndCarryTheirSamples) {
  ServiceOptions o;
  o.domain_id = ev4wd::testing::private_domain();
  o.scenario = "lanechange-80-high-mu";
  ServiceShell alloc_shell("allocator", ev4wd_ROLE_ALLOCATOR, {0}, o);
  ServiceShell wheel_shell("wheels", ev4wd_ROLE_WHEEL, {0, 1, 2, 3}, o);
  ServiceShell recorder_shell("recorder", ev4wd_ROLE_TOOL, {0}, o);
  ServiceShell plant_shell("plant", ev4wd_ROLE_PLANT, {0}, o);  // the plant's and motion's endpoints

  AllocatorEndpoints alloc(alloc_shell);
  EXPECT_FALSE(alloc.matched(o));
  const std::string lacks = alloc.pending(o);
  EXPECT_NE(lacks.find("ev4wd_WheelCommand_fl reader (wheel fl)"), std::string::npos) << lacks;
  EXPECT_NE(lacks.find("VehicleState writer (plant)"), std::string::npos) << lacks;
  EXPECT_NE(lacks.find("WheelState writers: 0 of 4"), std::string::npos) << lacks;

  const SimConfig cfg = make_sim_config(o);
  WheelHost host(cfg, {0, 1, 2, 3});
  WheelEndpoints wheels(wheel_shell, host, /*one_writer=*/false);
  ASSERT_EQ(wheels.wheels.size(), 4U);
  RecordIntake recorder(recorder_shell, /*realtime=*/false, nullptr, nullptr);

  dds::Participant& p = plant_shell.participant();
  const dds::Clock clock = plant_shell.clock();
  dds::Topic<ev4wd_VehicleState> vs_topic(p, clock);
  dds::Topic<ev4wd_MotionDemand> md_topic(p, clock);
  dds::Topic<ev4wd_PlantStep> ps_topic(p, clock);
  dds::Topic<ev4wd_WheelState> ws_topic(p, clock);
  dds::Writer<ev4wd_VehicleState> vs_writer(p, vs_topic, recorded_writer_spec(dds::TopicKind::kVehicleState, clock),
                                            "plant");
  dds::Writer<ev4wd_MotionDemand> md_writer(p, md_topic, recorded_writer_spec(dds::TopicKind::kMotionDemand, clock),
                                            "motion");
  dds::Writer<ev4wd_PlantStep> ps_writer(p, ps_topic, recorded_writer_spec(dds::TopicKind::kPlantStep, clock), "plant");
  dds::Reader<ev4wd_WheelState> ws_reader(p, ws_topic);  // the plant's

  ASSERT_TRUE(eventually([&] { return alloc.matched(o) && wheels.matched(o) && recorder.matched(o); }))
      << "allocator lacks" << alloc.pending(o) << "; the wheels lack" << wheels.pending(o);
  EXPECT_EQ(alloc.pending(o), "nothing");
  EXPECT_EQ(wheels.pending(o), "nothing");

  // A command of step 3 for each wheel, stamped, with the stamp of the state it was computed from.
  PerWheel<WheelCommandIn> commands{};
  PerWheel<ev4wd_WheelState> states{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    commands[w] = WheelCommandIn{WheelMode::kTorque, 10.0 * static_cast<double>(w + 1), 0.0, 0.0};
    states[w].stamp_ns = 1000 + static_cast<std::int64_t>(w);
  }
  RateLimitedLog log;
  alloc.write_commands(commands, 3, 5000, states, log);
  for (auto& h : wheels.wheels) {
    ev4wd_WheelCommand c{};
    dds_sample_info_t info{};
    ASSERT_TRUE(eventually([&] { return h->cmd_reader.take_one(c, &info) == 1; })) << "wheel " << h->w;
    EXPECT_EQ(c.wheel, h->w);
    EXPECT_EQ(c.step, 3U);
    EXPECT_EQ(c.torque_nm, 10.0 * static_cast<double>(h->w + 1));
    EXPECT_EQ(c.stamp_ns, 5000);
    EXPECT_EQ(c.state_stamp_ns, 1000 + static_cast<std::int64_t>(h->w));
    EXPECT_TRUE(h->from_allocator(info.publication_handle)) << "written with the allocator's identity";
  }

  RecordAssemblerConfig rc;
  rc.steps = 10;
  RecordAssembler assembler(rc);
  ev4wd_VehicleState v{};
  v.step = 0;
  v.vx_m_s = 22.0;
  ASSERT_GE(vs_writer.write(v), 0);
  vs_writer.flush();
  ASSERT_TRUE(eventually([&] {
    recorder.drain(assembler);
    return assembler.samples_received() >= 1;
  }));
  EXPECT_EQ(assembler.recorder_json()["samples_rejected"].get<std::uint64_t>(), 0U);
}

}  // namespace

// ev4wd-spy: its decoding and step counting (no DDS), one in-process check with writers of our own (bad samples are
// counted, never fatal), and the tool beside real runs started by the launcher: a lockstep run is reported (four
// wheels alive, allocator status, steps, every service DONE) and not disturbed (energy bit for bit the same with
// and without the spy); a wheel killed in a real-time run is reported lost while the others stay alive; bad
// options exit 2. Every process in its own group, killed and reaped by PID even when an assertion fails; private
// domain; no timing assertions.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include "alloc/strategy.hpp"
#include "control/wheel_unit.hpp"
#include "process.hpp"
#include "qos_view.hpp"
#include "spy.hpp"
#include "spy_helpers.hpp"
#include "xtypes.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::testing;

// ---- without DDS ----------------------------------------------------------------------------------------------

TEST(Spy, DecodesStatusAndHealthBitsByName) {
  EXPECT_TRUE(spy::alloc_status_names(alloc_status::kOk).empty());
  EXPECT_EQ(spy::alloc_status_names(alloc_status::kSaturated | alloc_status::kNoInputs),
            (std::vector<std::string>{"saturated", "no_inputs"}));
  EXPECT_EQ(spy::alloc_status_names(1U << 20), (std::vector<std::string>{"bit 20"}));
  // the names of summary.json (alloc/status_bits.hpp), the degraded mode's and the drive faults' too
  EXPECT_EQ(spy::alloc_status_names(alloc_status::kNoWheels | alloc_status::kDegraded),
            (std::vector<std::string>{"no_wheels", "degraded"}));
  EXPECT_EQ(spy::wheel_health_names(wheel_health::kDerated | (40U << wheel_health::kDeratePercentShift)),
            (std::vector<std::string>{"derated"}));
  EXPECT_EQ(spy::wheel_health_names(wheel_health::kVoltageLimited | wheel_health::kCommandStale),
            (std::vector<std::string>{"voltage_limited", "command_stale"}));
  EXPECT_EQ(spy::join_names(spy::wheel_health_names(wheel_health::kSafeState | wheel_health::kTorqueLimited)),
            "safe_state|torque_limited");
  EXPECT_EQ(spy::join_names({}), "ok");
}

TEST(Spy, CountsStepGapsPerInterval) {
  spy::StepStream s;
  for (const std::uint64_t k : {0U, 1U, 2U, 5U, 6U, 10U}) {
    s.valid(k, 0);
  }
  s.invalid(0);
  const spy::StreamCounts c = s.take_interval();
  EXPECT_EQ(c.samples, 6U);
  EXPECT_EQ(c.gaps, 2U);
  EXPECT_EQ(c.lost, 5U);  // 3, 4 and 7, 8, 9
  EXPECT_EQ(c.invalid, 1U);
  EXPECT_EQ(c.backwards, 0U);
  s.valid(0, 0);  // a new run
  EXPECT_EQ(s.take_interval().backwards, 1U);
  EXPECT_EQ(s.total().samples, 7U);
  EXPECT_EQ(s.total().lost, 5U);
  EXPECT_EQ(s.last_step(), 0U);
}

TEST(Spy, ParsesTopicGroups) {
  EXPECT_FALSE(spy::Groups{}.has(spy::Group::kPlantStep));  // default: all but plant-step
  EXPECT_TRUE(spy::Groups{}.has(spy::Group::kWheelState));
  const spy::Groups g = spy::parse_groups({"status", "allocator"});
  EXPECT_EQ(g.names(), (std::vector<std::string>{"status", "allocator"}));
  EXPECT_TRUE(spy::parse_groups({"all"}).has(spy::Group::kPlantStep));
  EXPECT_THROW(spy::parse_groups({"status", "wheels"}), std::invalid_argument);
}

TEST(Spy, SelectsTopicGroupsByTopicAndTypeRegex) {
  const spy::Groups wheels = spy::filter_groups(spy::Groups{}, spy::Filters("ev4wd_Wheel.*", ""));
  EXPECT_EQ(wheels.names(), (std::vector<std::string>{"wheel-state", "wheel-command"}));
  const spy::Groups rl = spy::filter_groups(spy::Groups{}, spy::Filters("ev4wd_WheelCommand_rl", ""));
  EXPECT_EQ(rl.names(), (std::vector<std::string>{"wheel-command"})) << "one of the four topics is enough";
  const spy::Groups by_type = spy::filter_groups(spy::Groups{}, spy::Filters("", "ev4wd::(ServiceStatus|RunControl)"));
  EXPECT_EQ(by_type.names(), (std::vector<std::string>{"status", "run"}));
  EXPECT_FALSE(spy::filter_groups(spy::Groups{}, spy::Filters("ev4wd_PlantStep", "")).has(spy::Group::kPlantStep))
      << "a filter narrows the groups asked for (plant-step is off by default), it does not add to them";
  EXPECT_THROW(spy::Filters("(", ""), std::regex_error);
}

// The spy cannot hold a writer back: best effort on every per-step topic (no acknowledgements, no retransmits, no
// writer history kept for it), reliable and transient-local only where the writers keep one sample per instance.
TEST(Spy, ObserverQosIsCompatibleAndNeverReliableOnPerStepTopics) {
  using dds::TopicKind;
  for (const TopicKind k : {TopicKind::kWheelCommand, TopicKind::kWheelState, TopicKind::kVehicleState,
                            TopicKind::kMotionDemand, TopicKind::kAllocatorStatus, TopicKind::kPlantStep}) {
    const dds::QosSpec s = spy::observer_spec(k);
    EXPECT_FALSE(s.reliable);
    EXPECT_FALSE(s.transient_local);
    EXPECT_GT(s.history_depth, 0) << "keep-last";
    EXPECT_EQ(s.deadline_ns, DDS_INFINITY) << "compatible with the real-time offer";
    EXPECT_EQ(s.liveliness_lease_ns, DDS_INFINITY) << "compatible with every lease";
  }
  for (const TopicKind k : {TopicKind::kRunControl, TopicKind::kServiceStatus}) {
    const dds::QosSpec s = spy::observer_spec(k);
    EXPECT_TRUE(s.reliable);
    EXPECT_TRUE(s.transient_local) << "a late spy still sees the last state";
    EXPECT_GT(s.history_depth, 0);
    EXPECT_EQ(dds::qos_spec(k, dds::Clock::kRealtime).history_depth, 1) << "the writer keeps one per instance";
  }
}

TEST(Spy, WheelLivelinessFromWriterIdentities) {
  std::array<dds::WriterInfo, 3> w{};
  auto name = [](dds::WriterInfo& i, const char* id) { std::snprintf(i.identity.data(), i.identity.size(), "%s", id); };
  name(w[0], "wheel=fl");
  w[0].matched = w[0].alive = true;
  name(w[1], "wheel=rl,rr");  // one writer for two wheels, its lease expired
  w[1].matched = true;
  name(w[2], "allocator");
  w[2].matched = w[2].alive = true;
  const spy::WheelLiveness l = spy::wheel_liveness(w);
  EXPECT_EQ(l.alive, 0b0001U);
  EXPECT_EQ(l.lost, 0b1100U);
  EXPECT_EQ(l.known, 0b1101U);
  EXPECT_EQ(spy::liveliness_name(w[1]), "lost");
  w[1].matched = false;
  EXPECT_EQ(spy::liveliness_name(w[1]), "gone");
}

TEST(Spy, RendersAReportWithoutAnySample) {
  const nlohmann::json r = {{"spy", {{"report", 1}, {"t_s", 1.0}, {"interval_s", 1.0}, {"final", false}}},
                            {"allocator", nullptr},
                            {"vehicle", nullptr},
                            {"topics", nlohmann::json::object()}};
  const std::string text = spy::render_text(r);
  EXPECT_NE(text.find("no AllocatorStatus seen"), std::string::npos) << text;
  EXPECT_NE(text.find("no VehicleState seen"), std::string::npos) << text;
}

// ---- the type decoder and the QoS check, without DDS ---------------------------------------------------------------

std::shared_ptr<spy::TypeNode> node(spy::TypeNode::Kind k, const char* name = "") {
  auto n = std::make_shared<spy::TypeNode>();
  n->kind = k;
  n->name = name;
  return n;
}

/// struct S { int16 a; double b; string c; sequence<uint8> d; E e; } with enum E { X, Y } and the given
/// extensibility.
std::shared_ptr<spy::TypeNode> test_type(spy::TypeNode::Extensibility ext) {
  using K = spy::TypeNode::Kind;
  auto e = node(K::kEnum, "E");
  e->names = {{0, "X"}, {1, "Y"}};
  auto seq = node(K::kSequence);
  seq->element = node(K::kUInt8);
  auto s = node(K::kStruct, "S");
  s->extensibility = ext;
  s->members = {{"a", 0, false, false, node(K::kInt16)},
                {"b", 1, false, false, node(K::kFloat64)},
                {"c", 2, false, false, node(K::kString)},
                {"d", 3, false, false, seq},
                {"e", 4, false, false, e}};
  return s;
}

template <typename T>
void put(std::vector<std::uint8_t>& b, T v) {
  std::array<std::uint8_t, sizeof(T)> raw{};
  std::memcpy(raw.data(), &v, sizeof(T));  // little-endian host (x86-64)
  b.insert(b.end(), raw.begin(), raw.end());
}

// The layout of XTypes 1.3, 7.4.3: XCDR1 aligns the double to 8 (relative to the end of the 4-byte header),
// XCDR2 to 4 and puts a DHEADER (byte count) before an appendable struct.
TEST(SpyDecoder, DecodesXcdr1AndXcdr2WithFieldNames) {
  std::vector<std::uint8_t> x1{0x00, 0x01, 0x00, 0x00};  // CDR little-endian
  put<std::int16_t>(x1, -3);
  x1.insert(x1.end(), 6, 0);  // padding to 8
  put<double>(x1, 2.5);
  put<std::uint32_t>(x1, 3);  // "hi\0"
  x1.insert(x1.end(), {'h', 'i', 0});
  x1.push_back(0);  // padding to 4
  put<std::uint32_t>(x1, 2);
  x1.insert(x1.end(), {7, 9});
  x1.insert(x1.end(), 2, 0);
  put<std::uint32_t>(x1, 1);
  const auto a = spy::decode_cdr(*test_type(spy::TypeNode::Extensibility::kFinal), x1);
  EXPECT_EQ(a.dump(), R"({"a":-3,"b":2.5,"c":"hi","d":[7,9],"e":"Y"})");
  EXPECT_EQ(spy::encoding_name(x1), "XCDR1 little-endian");

  std::vector<std::uint8_t> body;
  put<std::int16_t>(body, -3);
  body.insert(body.end(), 2, 0);  // padding to 4 only
  put<double>(body, 2.5);
  put<std::uint32_t>(body, 3);
  body.insert(body.end(), {'h', 'i', 0});
  body.push_back(0);
  put<std::uint32_t>(body, 2);
  body.insert(body.end(), {7, 9});
  body.insert(body.end(), 2, 0);
  put<std::uint32_t>(body, 0);
  std::vector<std::uint8_t> x2{0x00, 0x09, 0x00, 0x00};                 // D_CDR2 little-endian (appendable)
  put<std::uint32_t>(x2, static_cast<std::uint32_t>(body.size() + 4));  // a newer writer: 4 more bytes
  x2.insert(x2.end(), body.begin(), body.end());
  put<std::uint32_t>(x2, 0xdeadbeef);  // the member this reader does not know: skipped
  const auto b = spy::decode_cdr(*test_type(spy::TypeNode::Extensibility::kAppendable), x2);
  EXPECT_EQ(b.dump(), R"({"a":-3,"b":2.5,"c":"hi","d":[7,9],"e":"X"})");
  EXPECT_EQ(spy::field_at(b, "d.1"), 9);
  EXPECT_TRUE(spy::field_at(b, "d.5").is_null());
}

TEST(SpyDecoder, RefusesTruncatedSamplesNamingTheField) {
  std::vector<std::uint8_t> x1{0x00, 0x01, 0x00, 0x00};
  put<std::int16_t>(x1, 1);
  x1.insert(x1.end(), 6, 0);
  put<std::uint32_t>(x1, 0);  // half a double
  try {
    static_cast<void>(spy::decode_cdr(*test_type(spy::TypeNode::Extensibility::kFinal), x1));
    FAIL() << "a truncated sample must be refused";
  } catch (const spy::CdrError& e) {
    EXPECT_NE(std::string(e.what()).find("b"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("offset 12"), std::string::npos) << e.what();
  }
  EXPECT_THROW(static_cast<void>(spy::decode_cdr(*test_type(spy::TypeNode::Extensibility::kFinal),
                                                 std::vector<std::uint8_t>{0x00, 0x03, 0, 0, 1, 2, 3, 4})),
               spy::CdrError)
      << "PL_CDR (XCDR1 mutable) is not decoded: hex instead";
  EXPECT_EQ(spy::hex(std::vector<std::uint8_t>{0x00, 0xab, 0x10}), "00 ab 10");
}

// DDS 1.4, 2.2.3: a reader that requests more than the writer offers never matches.
TEST(SpyQos, RequestedVersusOfferedNamesThePolicies) {
  spy::QosCopy w(nullptr);
  spy::QosCopy r(nullptr);
  EXPECT_TRUE(spy::incompatible(w.get(), r.get()).empty()) << "defaults: reliable writer, best-effort reader";
  dds_qset_reliability(w.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_reliability(r.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(r.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_deadline(w.get(), DDS_MSECS(10));
  dds_qset_deadline(r.get(), DDS_MSECS(5));
  const auto m = spy::incompatible(w.get(), r.get());
  ASSERT_EQ(m.size(), 3U);
  EXPECT_EQ(m[0].policy, "RELIABILITY");
  EXPECT_EQ(m[0].offered, "best-effort");
  EXPECT_EQ(m[0].requested, "reliable");
  EXPECT_EQ(m[1].policy, "DURABILITY");
  EXPECT_EQ(m[2].policy, "DEADLINE");
  EXPECT_EQ(m[2].offered, "10ms");
  // The spy's own per-step readers: compatible with what our writers offer in real time.
  spy::QosCopy offer(nullptr);
  dds_qset_deadline(offer.get(), DDS_MSECS(5));
  dds_qset_liveliness(offer.get(), DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(50));
  spy::QosCopy spy_reader(nullptr);
  dds_qset_reliability(spy_reader.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  EXPECT_TRUE(spy::incompatible(offer.get(), spy_reader.get()).empty());
  EXPECT_EQ(spy::qos_line(offer.get(), true), "reliable volatile keep-last 1 deadline 5ms lease 50ms");
}

// ---- in process, with our own writers ----------------------------------------------------------------------------

TEST(Spy, CountsInvalidSamplesAndKeepsReporting) {
  setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml").c_str(), 1);
  dds::Participant writer_side(private_domain());
  dds::Topic<ev4wd_WheelState> topic(writer_side, dds::Clock::kRealtime);
  dds::Writer<ev4wd_WheelState> writer(writer_side, topic, "wheel=rl");
  dds::Participant spy_side(private_domain());
  spy::Spy s(spy_side, spy::parse_groups({"wheel-state"}));
  // Discovery, bounded (not a timing assertion: the bound only keeps a broken setup from hanging).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (writer.matched_readers() < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GE(writer.matched_readers(), 1);
  static_cast<void>(s.report(svc::now_ns(), 0.0, 1.0, false));  // nothing yet; resets the interval

  ev4wd_WheelState w{};
  w.wheel = 2;
  for (const std::uint64_t k : {1U, 2U, 3U, 7U}) {
    w.step = k;
    w.torque_nm = 10.0 * static_cast<double>(k);
    ASSERT_GE(writer.write(w), 0);
  }
  w.step = 8;
  w.torque_nm = std::numeric_limits<double>::quiet_NaN();
  ASSERT_GE(writer.write(w), 0);
  w.wheel = 9;  // no such wheel
  w.torque_nm = 1.0;
  w.step = 9;
  ASSERT_GE(writer.write(w), 0);
  // Everything written arrives (one process, loopback); bounded wait for it.
  nlohmann::json r;
  std::uint64_t samples = 0;
  std::uint64_t invalid = 0;
  const auto until2 = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((samples < 4 || invalid < 2) && std::chrono::steady_clock::now() < until2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    s.poll(svc::now_ns());
    r = s.report(svc::now_ns(), 1.0, 1.0, false);
    samples += r["topics"]["WheelState"]["samples"].get<std::uint64_t>();
    invalid += r["topics"]["WheelState"]["invalid"].get<std::uint64_t>();
    if (samples >= 4 && invalid >= 2) {
      break;
    }
  }
  EXPECT_EQ(samples, 4U);
  EXPECT_EQ(invalid, 2U);
  EXPECT_EQ(r["topics"]["WheelState"]["total_steps_lost"], 3U);  // 4, 5, 6
  const auto& rl = r["wheels"]["rl"];
  EXPECT_EQ(rl["step"], 7U) << "the invalid sample is not shown";
  EXPECT_EQ(rl["torque_nm"].get<double>(), 70.0);
  EXPECT_EQ(rl["e_copper_j"].get<double>(), 0.0) << "every field of WheelState, energies included";
  EXPECT_TRUE(rl.contains("p_iron_w") && rl.contains("u_q_v") && rl.contains("e_magnetic_change_j"));
  EXPECT_TRUE(rl["alive"].get<bool>());
  EXPECT_EQ(r["wheels_alive"], "rl");
  EXPECT_FALSE(r["wheels"]["fl"]["alive"].get<bool>());
  EXPECT_FALSE(r["wheels"]["fl"]["lost"].get<bool>()) << "never seen is not lost";
  EXPECT_EQ(r["wheels"]["fl"]["liveliness"], "none");
  // Both outputs survive NaN and the report goes on.
  EXPECT_NO_THROW(static_cast<void>(spy::render_text(r)));
  EXPECT_NO_THROW(static_cast<void>(r.dump()));
}

// A volatile ServiceStatus writer does not match the spy's transient-local reader: top says so instead of showing
// nothing.
TEST(Spy, ReportsAWriterIncompatibleWithItsReader) {
  setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml").c_str(), 1);
  dds::Participant writer_side(private_domain());
  dds::QosSpec volatile_status = dds::qos_spec(dds::TopicKind::kServiceStatus, dds::Clock::kRealtime);
  volatile_status.transient_local = false;
  dds::Topic<ev4wd_ServiceStatus> topic(writer_side, volatile_status);
  dds::Writer<ev4wd_ServiceStatus> writer(writer_side, topic, "tool");
  dds::Participant spy_side(private_domain());
  spy::Spy s(spy_side, spy::parse_groups({"status"}));
  nlohmann::json r;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);  // discovery, bounded
  do {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    s.poll(svc::now_ns());
    r = s.report(svc::now_ns(), 1.0, 1.0, false);
  } while (r["topics"]["ServiceStatus"]["incompatible_writers"] == 0 && std::chrono::steady_clock::now() < until);
  EXPECT_EQ(r["topics"]["ServiceStatus"]["incompatible_writers"], 1U);
  EXPECT_EQ(r["topics"]["ServiceStatus"]["incompatible_policy_id"], DDS_DURABILITY_QOS_POLICY_ID);
  EXPECT_EQ(r["topics"]["ServiceStatus"]["writers"], 0) << "never matched";
  EXPECT_NE(spy::render_text(r).find("incompatible"), std::string::npos);
}

// ---- the tool beside real runs --------------------------------------------------------------------------------

std::vector<std::string> spy_args(const std::string& out, const std::string& config, const char* interval) {
  return {bin("ev4wd-spy"),
          "--domain",
          std::to_string(private_domain()),
          "--json",
          "--interval",
          interval,
          "--duration",
          "300",  // a bound; the test stops it with SIGTERM once the run is over
          "--output",
          out,
          "--dds-config",
          std::string(EV4WD_CYCLONEDDS_DIR) + "/" + config};
}

/// Starts the spy and waits (bounded) for its first report: it is on the domain before the system starts.
void wait_for_first_report(const std::string& path) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < until) {
    if (slurp(path).find('\n') != std::string::npos) {
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL() << "no report from the spy in " << path;
}

std::vector<std::string> launch_args(const std::string& mode, const std::string& out, const std::string& config,
                                     const std::string& duration) {
  std::vector<std::string> a = launcher_args(mode, "accel-lanechange-decel", "static-qp", duration, out, config);
  a.insert(a.end(), {"--no-trace", "--timeout", "150"});
  return a;
}

const std::vector<std::string> kServices{"plant/0", "motion/0", "allocator/0", "wheel/0",
                                         "wheel/1", "wheel/2",  "wheel/3",     "tool/0"};

TEST(SpyRun, LockstepRunIsReportedAndNotDisturbed) {
  const std::string dir = temp_dir("spy-lockstep");
  const std::string lines = dir + "/spy.jsonl";
  {
    ProcessGroup spy(spy_args(lines, "single-host.xml", "0.1"), dir + "/spy.log");
    wait_for_first_report(lines);
    ProcessGroup up(launch_args("lockstep", dir + "/with", "single-host-batch.xml", "3"), dir + "/with.log");
    ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // a report after the run
    spy.terminate();
    ASSERT_EQ(spy.wait(std::chrono::seconds(30)), 0) << "SIGTERM: clean exit; see " << dir << "/spy.log";
  }
  {
    ProcessGroup up(launch_args("lockstep", dir + "/without", "single-host-batch.xml", "3"), dir + "/without.log");
    ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir;
  }
  const auto with = read_json(dir + "/with/summary.json");
  const auto without = read_json(dir + "/without/summary.json");
  // The spy does not disturb a lockstep run: the same numbers, bit for bit.
  EXPECT_EQ(with["energy_kj"].get<double>(), without["energy_kj"].get<double>());
  EXPECT_EQ(with["tracking_sse"]["vx"].get<double>(), without["tracking_sse"]["vx"].get<double>());
  EXPECT_EQ(with["steps"], without["steps"]);
  EXPECT_TRUE(with["recorder"]["complete"].get<bool>());

  const std::vector<nlohmann::json> reports = read_lines(lines);
  ASSERT_GE(reports.size(), 2U) << lines;
  const nlohmann::json& last = reports.back();
  EXPECT_TRUE(last["spy"]["final"].get<bool>());
  // Default --subscribe always: the per-step readers exist from the start (the start barriers count only reliable
  // readers, so the run above is the same as without the spy), and the run's first step is seen.
  EXPECT_EQ(last["spy"]["subscribe"], "always");
  EXPECT_TRUE(last["spy"]["subscribed"].get<bool>());
  EXPECT_EQ(last["spy"]["subscribe_errors"], 0U);
  ASSERT_FALSE(last["topics"]["VehicleState"]["first_step"].is_null()) << lines;
  EXPECT_EQ(last["topics"]["VehicleState"]["first_step"], 0U) << "step 0 seen";
  EXPECT_EQ(last["topics"]["VehicleState"]["incompatible_writers"], 0U);
  EXPECT_EQ(last["topics"]["ServiceStatus"]["incompatible_writers"], 0U);
  bool four_alive = false;
  bool allocator_seen = false;
  bool start_seen = false;
  std::uint64_t previous_step = 0;
  std::set<std::uint64_t> steps;
  for (const auto& r : reports) {
    four_alive = four_alive || (r["wheels_alive_mask"] == 15U && r["wheels"]["fl"]["alive"].get<bool>() &&
                                r["wheels"]["fr"]["alive"].get<bool>() && r["wheels"]["rl"]["alive"].get<bool>() &&
                                r["wheels"]["rr"]["alive"].get<bool>());
    if (r["allocator"].is_object()) {
      allocator_seen = true;
      EXPECT_TRUE(r["allocator"]["status_names"].is_array());
      EXPECT_EQ(r["allocator"]["wheels_alive_mask"], 15U) << "lockstep: the allocator counts every wheel";
    }
    for (const auto& c : r["run_control"]["seen"]) {
      start_seen = start_seen || c["command"] == "RUN_START";
    }
    if (r["vehicle"].is_object()) {
      const auto k = r["vehicle"]["step"].get<std::uint64_t>();
      EXPECT_GE(k, previous_step) << "steps never go backwards within one run";
      previous_step = k;
      steps.insert(k);
    }
    for (const auto& [name, t] : r["topics"].items()) {
      EXPECT_EQ(t["invalid"], 0U) << name;
    }
  }
  EXPECT_TRUE(four_alive);
  EXPECT_TRUE(allocator_seen);
  EXPECT_TRUE(start_seen);
  // Steps advance to the end of the run (3 s of 1 ms steps).
  ASSERT_TRUE(last["vehicle"].is_object());
  ASSERT_EQ(last["vehicle"]["fz_n"].size(), 4U) << "the per-tire arrays";
  for (const auto& fz : last["vehicle"]["fz_n"]) {
    EXPECT_GT(fz.get<double>(), 0.0) << "every tire carries load";
  }
  EXPECT_GE(last["vehicle"]["step"].get<std::uint64_t>(), with["steps"].get<std::uint64_t>() - 1);
  EXPECT_GE(last["allocator"]["step"].get<std::uint64_t>(), with["steps"].get<std::uint64_t>() - 1);
  EXPECT_GT(last["topics"]["WheelState"]["total_samples"].get<std::uint64_t>(), 0U);
  EXPECT_GT(last["topics"]["WheelCommand"]["total_samples"].get<std::uint64_t>(), 0U);
  for (const auto& k : kServices) {
    ASSERT_TRUE(last["services"].contains(k)) << k;
    EXPECT_EQ(last["services"][k]["state"], "DONE") << k;
    EXPECT_EQ(last["services"][k]["fault_code"], 0U) << k;
  }
}

TEST(SpyRun, RealtimeWheelKillIsReportedWhileTheOthersStayAlive) {
  const std::string dir = temp_dir("spy-kill");
  const std::string lines = dir + "/spy.jsonl";
  std::vector<std::string> spy_cmd = spy_args(lines, "single-host.xml", "0.25");
  spy_cmd.insert(spy_cmd.end(), {"--subscribe", "run"});  // the other mode: per-step readers from RUN_START
  ProcessGroup spy(spy_cmd, dir + "/spy.log");
  wait_for_first_report(lines);
  std::vector<std::string> args = launch_args("realtime", dir + "/up", "single-host.xml", "4");
  args.insert(args.end(), {"--kill-wheel", "rl@1"});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(120)), 0) << "see " << dir;
  spy.terminate();
  ASSERT_EQ(spy.wait(std::chrono::seconds(30)), 0) << "see " << dir << "/spy.log";

  const std::vector<nlohmann::json> reports = read_lines(lines);
  ASSERT_FALSE(reports.empty()) << lines;
  EXPECT_EQ(reports.back()["spy"]["subscribe"], "run");
  EXPECT_EQ(reports.back()["spy"]["subscriptions"], 1U) << "per-step readers created once, at RUN_START";
  EXPECT_FALSE(reports.back()["spy"]["subscribed"].get<bool>()) << "... and deleted at RUN_STOP";
  // Before the kill: all four alive; after it, while the others run on: rl lost, fl, fr, rr alive, and the
  // allocator (seen through the spy) allocates without rl.
  std::size_t all_four = reports.size();
  std::size_t rl_lost = reports.size();
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const auto& w = reports[i]["wheels"];
    const bool others = w["fl"]["alive"].get<bool>() && w["fr"]["alive"].get<bool>() && w["rr"]["alive"].get<bool>();
    if (all_four == reports.size() && others && w["rl"]["alive"].get<bool>()) {
      all_four = i;
    }
    if (all_four < i && others && !w["rl"]["alive"].get<bool>() && w["rl"]["lost"].get<bool>()) {
      rl_lost = i;
      break;
    }
  }
  ASSERT_LT(all_four, reports.size()) << "never saw four wheels alive; " << lines;
  ASSERT_LT(rl_lost, reports.size()) << "never saw rl lost with the others alive; " << lines;
  const auto& r = reports[rl_lost];
  EXPECT_EQ(r["wheels_alive"], "fl,fr,rr");
  EXPECT_EQ(r["wheels_alive_mask"], 0b1011U);
  EXPECT_EQ(r["wheels"]["rl"]["liveliness"], "lost") << "killed: still matched, lease expired";
  // Soon after (their own leases: 100 ms for ServiceStatus; the allocator declares the loss after one WheelState
  // lease too): rl's ServiceStatus writer is lost while wheel fl's is alive, and the allocator, seen through the
  // spy, allocates without rl.
  bool status_lost = false;
  bool allocator_without_rl = false;
  for (std::size_t i = rl_lost; i < reports.size(); ++i) {
    const auto& s = reports[i]["services"];
    status_lost = status_lost || (s["wheel/2"]["writer"] == "lost" && s["wheel/0"]["writer"] == "alive");
    allocator_without_rl = allocator_without_rl || (reports[i]["allocator"].is_object() &&
                                                    reports[i]["allocator"]["wheels_alive"] == "fl,fr,rr");
  }
  EXPECT_TRUE(status_lost) << lines;
  EXPECT_TRUE(allocator_without_rl) << lines;
}

TEST(SpyRun, BadOptionsAreRefusedWithExitCode2) {
  const std::string dir = temp_dir("spy-options");
  const std::vector<std::vector<std::string>> cases{{"--interval", "0"},
                                                    {"--interval", "fast"},
                                                    {"--duration", "-1"},
                                                    {"--topics", "status,wheels"},
                                                    {"--domain", "999"},
                                                    {"--dds-config", dir + "/no-such-file.xml"},
                                                    {"--output", dir + "/no-such-dir/spy.jsonl"},
                                                    {"--log-level", "loud"},
                                                    {"--no-such-option"},
                                                    {"extra-argument"}};
  for (const auto& extra : cases) {
    std::vector<std::string> args{bin("ev4wd-spy"), "--domain", std::to_string(private_domain()), "--duration", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string log = dir + "/bad.log";
    ProcessGroup p(args, log);
    EXPECT_EQ(p.wait(std::chrono::seconds(30)), 2) << extra[0];
    const std::string text = slurp(log);
    EXPECT_FALSE(text.empty()) << extra[0] << ": a message says why";
  }
  ProcessGroup help({bin("ev4wd-spy"), "--help"}, dir + "/help.log");
  EXPECT_EQ(help.wait(std::chrono::seconds(30)), 0);
  EXPECT_NE(slurp(dir + "/help.log").find("--json"), std::string::npos);
}

TEST(SpyRun, SubcommandsRefuseBadCommandLinesWithExitCode2) {
  const std::string dir = temp_dir("spy-sub-options");
  const std::string domain = std::to_string(private_domain());
  const std::vector<std::vector<std::string>> cases{{"ps", "--wait", "-1"},
                                                    {"ls", "--topic", "(unclosed"},
                                                    {"events", "--duration", "-2"},
                                                    {"echo"},  // TOPIC missing
                                                    {"echo", "probe_Readings", "--csv", "--json"},
                                                    {"typeof"},
                                                    {"hz", "--interval", "0"},
                                                    {"bw", "--no-such-option"},
                                                    {"no-such-subcommand"}};
  for (const auto& c : cases) {
    std::vector<std::string> args{bin("ev4wd-spy")};
    args.insert(args.end(), c.begin(), c.end());
    if (c[0] != "no-such-subcommand") {
      args.insert(args.end(), {"--domain", domain});
    }
    ProcessGroup p(args, dir + "/bad.log");
    EXPECT_EQ(p.wait(std::chrono::seconds(30)), 2) << c[0] << " " << (c.size() > 1 ? c[1] : "");
    EXPECT_FALSE(slurp(dir + "/bad.log").empty()) << c[0] << ": a message says why";
  }
  ProcessGroup help({bin("ev4wd-spy"), "help"}, dir + "/help.log");
  EXPECT_EQ(help.wait(std::chrono::seconds(30)), 0);
  for (const char* sub : {"top", "ps", "ls", "events", "echo", "typeof", "hz", "bw"}) {
    EXPECT_NE(slurp(dir + "/help.log").find(sub), std::string::npos) << sub;
  }
}

// ---- a foreign participant: plain Cyclone C, a type of its own (tests/tools/probe) ---------------------------------

/// Waits (bounded, 30 s) until `path` has `n` lines that contain every one of `parts`.
bool wait_for_lines(const std::string& path, const std::vector<std::string>& parts, int n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < until) {
    std::ifstream f(path);
    int found = 0;
    for (std::string line; std::getline(f, line);) {
      found += std::all_of(parts.begin(), parts.end(),
                           [&](const std::string& p) { return line.find(p) != std::string::npos; })
                   ? 1
                   : 0;
    }
    if (found >= n) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// One CSV line split into its fields ("a,\"[1,2]\",b": three; doubled quotes inside quotes are one quote).
std::vector<std::string> csv_fields(const std::string& row) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < row.size(); ++i) {
    const char c = row[i];
    if (c == '"') {
      if (quoted && i + 1 < row.size() && row[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else {
        quoted = !quoted;
      }
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

/// Runs `ev4wd-spy SUB --domain D ARGS... --output OUT` to its end (bounded) and returns its exit code.
int run_spy(const std::string& sub, std::vector<std::string> args, const std::string& out, const std::string& log) {
  std::vector<std::string> a{
      bin("ev4wd-spy"), sub, "--domain",     std::to_string(private_domain()),
      "--output",       out, "--dds-config", std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml"};
  a.insert(a.end(), args.begin(), args.end());
  ProcessGroup p(a, log);
  return p.wait(std::chrono::seconds(90));
}

TEST(SpyProbe, PsListsTheForeignParticipantWithItsPidAndEndpoints) {
  const std::string dir = temp_dir("spy-probe-ps");
  Probe probe(dir);
  ASSERT_EQ(run_spy("ps", {"--json", "--wait", "3"}, dir + "/ps.json", dir + "/ps.log"), 0) << dir;
  const auto lines = read_lines(dir + "/ps.json");
  ASSERT_EQ(lines.size(), 1U);
  const nlohmann::json* found = nullptr;
  const nlohmann::json* self = nullptr;
  for (const auto& p : lines[0]["participants"]) {
    if (p["pid"] == probe.pid()) {
      found = &p;
    }
    if (p["self"].get<bool>()) {
      self = &p;
    }
  }
  ASSERT_NE(found, nullptr) << "no participant with the probe's pid " << probe.pid() << ": " << lines[0].dump();
  EXPECT_EQ((*found)["process"], "ev4wd-test-probe");
  EXPECT_EQ((*found)["vendor"], "Eclipse Cyclone DDS");
  EXPECT_FALSE((*found)["host"].get<std::string>().empty());
  std::set<std::string> writers;
  for (const auto& w : (*found)["writers"]) {
    writers.insert(w["topic"].get<std::string>() + " " + w["type"].get<std::string>());
    EXPECT_EQ(w["typeinfo"].get<bool>(), w["topic"] != "probe_Bare") << "Cyclone 0.10 offers type information";
  }
  EXPECT_EQ(writers, (std::set<std::string>{"probe_Bare probe::Bare", "probe_Changing probe::Changing",
                                            "probe_Mismatch probe::Reading", "probe_Readings probe::Reading",
                                            "probe_Tagged probe::Tagged"}));
  ASSERT_EQ((*found)["readers"].size(), 1U);
  EXPECT_EQ((*found)["readers"][0]["qos"]["reliability"], "reliable");
  EXPECT_EQ((*found)["readers"][0]["qos"]["durability"], "transient-local");
  ASSERT_NE(self, nullptr) << "the spy lists itself";
  EXPECT_EQ((*self)["process"], "ev4wd-spy");
  EXPECT_TRUE((*self)["writers"].empty()) << "the spy never writes";
  // A filter keeps only participants with a matching endpoint.
  ASSERT_EQ(run_spy("ps", {"--json", "--wait", "3", "--topic", "no_such_.*"}, dir + "/none.json", dir + "/none.log"),
            0);
  EXPECT_TRUE(read_lines(dir + "/none.json")[0]["participants"].empty());
  EXPECT_EQ(probe.stop(), 0);
}

TEST(SpyProbe, LsShowsTheForeignTopicsWithCountsQosAndTheIncompatiblePair) {
  const std::string dir = temp_dir("spy-probe-ls");
  Probe probe(dir);
  ASSERT_EQ(run_spy("ls", {"--json", "--wait", "3", "--topic", "probe_(Readings|Mismatch)"}, dir + "/ls.json",
                    dir + "/ls.log"),
            0);
  const auto lines = read_lines(dir + "/ls.json");
  ASSERT_EQ(lines.size(), 1U);
  std::map<std::string, nlohmann::json> topics;
  for (const auto& t : lines[0]["topics"]) {
    topics[t["topic"].get<std::string>()] = t;
  }
  ASSERT_EQ(topics.size(), 2U) << lines[0].dump();
  const auto& r = topics["probe_Readings"];
  EXPECT_EQ(r["types"], nlohmann::json::array({"probe::Reading"}));
  EXPECT_EQ(r["writers"], 1);
  EXPECT_EQ(r["readers"], 0);
  EXPECT_EQ(r["incompatible_pairs"], 0);
  EXPECT_TRUE(r["typeinfo"].get<bool>());
  EXPECT_EQ(r["writer_qos"], nlohmann::json::array({"reliable volatile keep-last 1 deadline 100ms lease 200ms"}));
  const auto& m = topics["probe_Mismatch"];
  EXPECT_EQ(m["writers"], 1);
  EXPECT_EQ(m["readers"], 1);
  EXPECT_EQ(m["incompatible_pairs"], 1);
  EXPECT_EQ(probe.stop(), 0);
}

TEST(SpyProbe, EchoDecodesTheForeignTypeByTypeLookup) {
  const std::string dir = temp_dir("spy-probe-echo");
  Probe probe(dir);
  ASSERT_EQ(run_spy("echo", {"probe_Readings", "--json", "--count", "6"}, dir + "/echo.json", dir + "/echo.log"), 0)
      << dir;
  const auto lines = read_lines(dir + "/echo.json");
  ASSERT_EQ(lines.size(), 7U) << "a header and six samples; " << dir;
  EXPECT_TRUE(lines[0]["decoded"].get<bool>()) << lines[0].dump();
  EXPECT_EQ(lines[0]["type"], "probe::Reading");
  const std::array<const char*, 3> moods{"CALM", "BUSY", "ALARM"};
  std::uint64_t previous = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto& s = lines[i]["sample"];
    ASSERT_TRUE(s.is_object()) << lines[i].dump();
    const auto seq = s["seq"].get<std::uint64_t>();
    if (i > 1) {
      EXPECT_GT(seq, previous);
    }
    previous = seq;
    // What probe.c writes for this seq, field by field.
    EXPECT_EQ(s["sensor"], 7);
    EXPECT_EQ(s["label"], "reading-" + std::to_string(seq));
    EXPECT_EQ(s["values"][0].get<double>(), static_cast<double>(seq));
    EXPECT_EQ(s["values"][1].get<double>(), static_cast<double>(seq) / 2.0);
    EXPECT_EQ(s["values"][2].get<double>(), -1.25);
    ASSERT_EQ(s["samples"].size(), seq % 3);
    for (std::size_t k = 0; k < s["samples"].size(); ++k) {
      EXPECT_EQ(s["samples"][k].get<double>(), 0.5 + static_cast<double>(k));
    }
    EXPECT_EQ(s["mood"], moods[seq % 3]);
    EXPECT_EQ(s["where"]["x"].get<double>(), 1.5);
    EXPECT_EQ(s["where"]["y"].get<double>(), -2.25);
  }
  // One field; CSV with one column per field (the sequence in one cell); typeof.
  ASSERT_EQ(
      run_spy("echo", {"probe_Readings", "--field", "where.y", "--count", "2"}, dir + "/field.txt", dir + "/field.log"),
      0);
  const std::string field = slurp(dir + "/field.txt");
  EXPECT_NE(field.find("\n-2.25\n-2.25\n"), std::string::npos) << field;
  ASSERT_EQ(run_spy("echo", {"probe_Readings", "--csv", "--count", "3"}, dir + "/echo.csv", dir + "/csv.log"), 0);
  std::ifstream csv(dir + "/echo.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "sensor,seq,label,values.0,values.1,values.2,samples,mood,where.x,where.y");
  int rows = 0;
  for (std::string row; std::getline(csv, row);) {
    ++rows;
    const std::vector<std::string> f = csv_fields(row);
    ASSERT_EQ(f.size(), 10U) << row;
    EXPECT_EQ(f[2], "reading-" + f[1]) << row;
    EXPECT_EQ(nlohmann::json::parse(f[6]).size(), std::stoull(f[1]) % 3) << "the sequence, one cell: " << row;
    EXPECT_EQ(f[9], "-2.25") << row;
  }
  EXPECT_EQ(rows, 3);
  ASSERT_EQ(run_spy("typeof", {"probe_Readings"}, dir + "/typeof.txt", dir + "/typeof.log"), 0);
  const std::string idl = slurp(dir + "/typeof.txt");
  EXPECT_NE(idl.find("@appendable struct probe::Reading"), std::string::npos) << idl;
  EXPECT_NE(idl.find("sequence<float32> samples;"), std::string::npos) << idl;
  EXPECT_NE(idl.find("enum probe::Mood { CALM=0 BUSY=1 ALARM=2 } mood;"), std::string::npos) << idl;
  // A type the decoder does not read (a union): raw CDR in hex, and the reason names the union.
  ASSERT_EQ(run_spy("echo", {"probe_Tagged", "--json", "--count", "2"}, dir + "/tagged.json", dir + "/tagged.log"), 0);
  const auto tagged = read_lines(dir + "/tagged.json");
  ASSERT_EQ(tagged.size(), 3U) << dir;
  EXPECT_FALSE(tagged[0]["decoded"].get<bool>());
  EXPECT_NE(tagged[0]["how"].get<std::string>().find("union probe::Choice"), std::string::npos) << tagged[0].dump();
  for (std::size_t i = 1; i < tagged.size(); ++i) {
    EXPECT_EQ(tagged[i]["encoding"], "XCDR1 little-endian") << tagged[i].dump();
    // header, id, discriminator 1, count = id: 4 + 4 + 4 + 4 bytes
    EXPECT_EQ(tagged[i]["size"], 16U) << tagged[i].dump();
    EXPECT_TRUE(tagged[i]["hex"].get<std::string>().starts_with("00 01 00 00 ")) << tagged[i].dump();
    EXPECT_FALSE(tagged[i]["why"].get<std::string>().empty());
  }
  // A mutable type (XCDR2 member headers) with an optional member, decoded in declaration order.
  ASSERT_EQ(run_spy("echo", {"probe_Changing", "--json", "--count", "4"}, dir + "/changing.json", dir + "/ch.log"), 0);
  const auto changing = read_lines(dir + "/changing.json");
  ASSERT_EQ(changing.size(), 5U) << dir;
  EXPECT_TRUE(changing[0]["decoded"].get<bool>()) << changing[0].dump();
  for (std::size_t i = 1; i < changing.size(); ++i) {
    const auto& c = changing[i]["sample"];
    const auto id = c["id"].get<std::uint64_t>();
    if (id % 2 == 0) {
      EXPECT_EQ(c["maybe"].get<double>(), static_cast<double>(id) / 4.0) << c.dump();
    } else {
      EXPECT_TRUE(c["maybe"].is_null()) << c.dump();
    }
    EXPECT_EQ(c["name"], "changing");
    EXPECT_EQ(c["inner"], nlohmann::json({{"level", 7}, {"tag", "in"}}));
    ASSERT_EQ(c["history"].size(), id % 2) << c.dump();
    if (id % 2 == 1) {
      EXPECT_EQ(c["history"][0], nlohmann::json({{"level", 1}, {"tag", "h"}}));
    }
  }
  EXPECT_NE(slurp(dir + "/changing.json").find(R"("sample":{"id":)"), std::string::npos) << "declaration order";
  // A writer without type information: a raw reader of its type name, raw CDR in hex, saying so.
  ASSERT_EQ(run_spy("echo", {"probe_Bare", "--json", "--count", "2"}, dir + "/bare.json", dir + "/bare.log"), 0);
  const auto bare = read_lines(dir + "/bare.json");
  ASSERT_EQ(bare.size(), 3U) << dir;
  EXPECT_FALSE(bare[0]["decoded"].get<bool>());
  EXPECT_NE(bare[0]["how"].get<std::string>().find("no type information"), std::string::npos) << bare[0].dump();
  for (std::size_t i = 1; i < bare.size(); ++i) {
    // header, n, "bare" with its length and terminator, padding: 4 + 4 + 4 + 5 + 3
    EXPECT_EQ(bare[i]["size"], 20U) << bare[i].dump();
    const std::string h = bare[i]["hex"].get<std::string>();
    EXPECT_TRUE(h.starts_with("00 01 ")) << h;
    EXPECT_NE(h.find("05 00 00 00 62 61 72 65 00"), std::string::npos) << "the string \"bare\": " << h;
  }
  EXPECT_EQ(probe.stop(), 0);
}

TEST(SpyProbe, EventsReportTheParticipantItsEndpointsAndTheDeliberateIncompatibleQos) {
  const std::string dir = temp_dir("spy-probe-events");
  const std::string out = dir + "/events.jsonl";
  ProcessGroup events(
      {bin("ev4wd-spy"), "events", "--domain", std::to_string(private_domain()), "--json", "--subscribe", "--duration",
       "120", "--output", out, "--dds-config", std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml"},
      dir + "/events.log");
  // The spy lists itself first: then it is on the domain before the probe.
  ASSERT_TRUE(wait_for_log(out, "participant_appeared", std::chrono::seconds(30))) << out;
  pid_t probe_pid = -1;
  {
    Probe probe(dir);
    probe_pid = probe.pid();
    EXPECT_TRUE(wait_for_log(out, "incompatible_qos", std::chrono::seconds(30))) << out;
    // The spy reads probe_Readings (best effort, the writer's 100 ms deadline requested); a stopped probe misses
    // its deadline and, after its 200 ms lease, loses its liveliness; it regains it when it goes on.
    EXPECT_TRUE(wait_for_lines(out, {"liveliness_alive", "probe_Readings"}, 1)) << out;
    EXPECT_TRUE(wait_for_lines(out, {"first_sample", "probe_Readings"}, 1)) << out;  // an instance to miss
    probe.pause(true);
    EXPECT_TRUE(wait_for_lines(out, {"liveliness_lost", "probe_Readings"}, 1)) << out;
    EXPECT_TRUE(wait_for_lines(out, {"deadline_missed", "probe_Readings"}, 1)) << out;
    probe.pause(false);
    EXPECT_TRUE(wait_for_lines(out, {"liveliness_alive", "probe_Readings"}, 2)) << out;
    EXPECT_EQ(probe.stop(), 0);
  }
  EXPECT_TRUE(wait_for_log(out, "participant_left", std::chrono::seconds(30))) << "a clean exit is seen at once";
  events.terminate();
  ASSERT_EQ(events.wait(std::chrono::seconds(30)), 0);
  bool appeared = false;
  bool left = false;
  bool writer = false;
  bool watching = false;
  bool lost = false;
  bool regained = false;
  int incompatible = 0;
  for (const auto& e : read_lines(out)) {
    const std::string ev = e["event"].get<std::string>();
    if (ev == "participant_appeared" && e["participant"]["pid"] == probe_pid) {
      appeared = true;
      EXPECT_EQ(e["participant"]["process"], "ev4wd-test-probe");
    }
    left = left || (ev == "participant_left" && e["participant"]["pid"] == probe_pid);
    writer = writer || (ev == "writer_appeared" && e["topic"] == "probe_Readings" && e["endpoint"]["pid"] == probe_pid);
    watching = watching || (ev == "watching" && e["topic"] == "probe_Readings" && e["deadline"] == "100ms");
    if (ev == "liveliness_lost" && e["topic"] == "probe_Readings") {
      lost = true;
      EXPECT_EQ(e["alive_writers"], 0);
    }
    regained = regained || (lost && ev == "liveliness_alive" && e["topic"] == "probe_Readings");
    EXPECT_NE(ev, "not_watched") << e.dump();
    if (ev == "incompatible_qos") {
      ++incompatible;
      EXPECT_EQ(e["topic"], "probe_Mismatch");
      EXPECT_EQ(e["writer"]["pid"], probe_pid);
      EXPECT_EQ(e["reader"]["pid"], probe_pid);
      ASSERT_EQ(e["policies"].size(), 2U) << e.dump();
      EXPECT_EQ(e["policies"][0]["policy"], "RELIABILITY");
      EXPECT_EQ(e["policies"][0]["offered"], "best-effort");
      EXPECT_EQ(e["policies"][0]["requested"], "reliable");
      EXPECT_EQ(e["policies"][1]["policy"], "DURABILITY");
      EXPECT_EQ(e["policies"][1]["offered"], "volatile");
      EXPECT_EQ(e["policies"][1]["requested"], "transient-local");
    }
  }
  EXPECT_TRUE(appeared);
  EXPECT_TRUE(writer);
  EXPECT_TRUE(left);
  EXPECT_TRUE(watching);
  EXPECT_TRUE(lost);
  EXPECT_TRUE(regained);
  EXPECT_EQ(incompatible, 1) << "the pair, reported once";
}

TEST(SpyProbe, HzAndBwMeasureTheForeignTopic) {
  const std::string dir = temp_dir("spy-probe-hz");
  Probe probe(dir);
  ASSERT_EQ(run_spy("hz", {"probe_Readings", "--json", "--interval", "1", "--duration", "4"}, dir + "/hz.jsonl",
                    dir + "/hz.log"),
            0);
  std::uint64_t samples = 0;
  std::uint64_t bytes = 0;
  double interval_min_s = 1e9;
  for (const auto& r : read_lines(dir + "/hz.jsonl")) {
    if (!r["topics"].contains("probe_Readings")) {
      continue;
    }
    const auto& t = r["topics"]["probe_Readings"];
    EXPECT_EQ(t["type"], "probe::Reading");
    samples += t["samples"].get<std::uint64_t>();
    bytes += t["bytes"].get<std::uint64_t>();
    if (t.contains("interval_min_s")) {
      interval_min_s = std::min(interval_min_s, t["interval_min_s"].get<double>());
      EXPECT_LE(t["interval_min_s"].get<double>(), t["interval_mean_s"].get<double>());
      EXPECT_LE(t["interval_mean_s"].get<double>(), t["interval_max_s"].get<double>());
    }
    if (t["samples"].get<std::uint64_t>() > 0) {
      EXPECT_LE(t["size_min"].get<std::uint64_t>(), t["size_max"].get<std::uint64_t>());
      // The smallest serialized Reading: header 4 + DHEADER 4 + sensor 4 + pad 4 + seq 8 + label ("reading-N"
      // and its terminator, >= 14 with its length) + values 24 + sequence length 4 + mood 4 + where 16.
      EXPECT_GE(t["size_min"].get<std::uint64_t>(), 80U);
    }
  }
  EXPECT_GT(samples, 0U) << dir;
  EXPECT_GT(bytes, samples * 80U);
  // The probe sleeps 20 ms between writes: no two of its samples are closer in source time.
  EXPECT_GE(interval_min_s, 0.0195);
  ASSERT_EQ(run_spy("bw", {"--topic", "probe_.*", "--json", "--interval", "1", "--duration", "2"}, dir + "/bw.jsonl",
                    dir + "/bw.log"),
            0);
  const auto last = read_lines(dir + "/bw.jsonl").back();
  EXPECT_TRUE(last["topics"].contains("probe_Readings")) << last.dump();
  EXPECT_TRUE(last["topics"].contains("probe_Mismatch")) << "a topic without samples is listed too";
  EXPECT_EQ(probe.stop(), 0);
}

// ---- the bar: ps --json on a running system ----------------------------------------------------------------------

TEST(SpyRun, PsJsonListsEveryServiceOfARunningSystemWithItsPid) {
  const std::string dir = temp_dir("spy-ps-system");
  ProcessGroup up(launch_args("realtime", dir + "/up", "single-host.xml", "30"), dir + "/up.log");
  // The services' PIDs as the operating system knows them (the launcher's process group).
  std::map<std::string, pid_t> expected;
  nlohmann::json listed;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool complete = false;
  while (!complete && std::chrono::steady_clock::now() < until) {
    expected = {{"ev4wd-launch", up.pid()},
                {"ev4wd-plant", pid_in_group(up.pid(), "ev4wd-plant")},
                {"ev4wd-motion", pid_in_group(up.pid(), "ev4wd-motion")},
                {"ev4wd-allocator", pid_in_group(up.pid(), "ev4wd-allocator")},
                {"ev4wd-recorder", pid_in_group(up.pid(), "ev4wd-recorder")}};
    for (const char* w : {"fl", "fr", "rl", "rr"}) {
      expected[std::string("ev4wd-wheel/") + w] = wheel_pid_in_group(up.pid(), w);
    }
    ASSERT_EQ(run_spy("ps", {"--json", "--wait", "2"}, dir + "/ps.json", dir + "/ps.log"), 0);
    listed = read_lines(dir + "/ps.json").at(0);
    std::set<pid_t> pids;
    for (const auto& p : listed["participants"]) {
      pids.insert(static_cast<pid_t>(p["pid"].get<std::int64_t>()));
    }
    complete = std::all_of(expected.begin(), expected.end(),
                           [&](const auto& e) { return e.second > 0 && pids.contains(e.second); });
  }
  ASSERT_TRUE(complete) << listed.dump(1) << "\nsee " << dir;
  for (const auto& [name, pid] : expected) {
    const auto it = std::find_if(listed["participants"].begin(), listed["participants"].end(),
                                 [&](const nlohmann::json& p) { return p["pid"] == pid; });
    ASSERT_NE(it, listed["participants"].end()) << name;
    EXPECT_EQ((*it)["process"], name.substr(0, name.find('/'))) << name;
    EXPECT_EQ((*it)["vendor"], "Eclipse Cyclone DDS");
    EXPECT_FALSE((*it)["writers"].empty()) << name << " writes its ServiceStatus (or RunControl)";
  }
  up.terminate();  // the run itself is not what this test is about: stopped, reaped
  static_cast<void>(up.wait(std::chrono::seconds(60)));
}

}  // namespace

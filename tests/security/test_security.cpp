// DDS Security (docs/security.md) with the PKI deploy/security/make-pki makes in a temporary directory: a secured
// lockstep run reproduces ev4wd-sim; on a secured real-time wheel, the attacks that an unsecured system obeys (a
// second "allocator" on the wheel's command topic; a participant from another CA; the spy's identity; a wheel
// writing another wheel's state) never reach it; an expired permissions document is refused.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <thread>

#include "../services/process.hpp"
#include "dds/all.hpp"
#include "runtime/shell.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::dds;
using namespace ev4wd::testing;
namespace fs = std::filesystem;

/// Runs deploy/security/make-pki OPTIONS TARGET (output in TARGET.log); returns its exit code.
int run_make_pki(const std::string& target, const std::string& options) {
  const std::string cmd = std::string(EV4WD_SOURCE_DIR) + "/deploy/security/make-pki " + options + " " + target + " >" +
                          target + ".log 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// A PKI of this test process, made on first use (ctest runs every test in a process of its own).
const std::string& pki(const std::string& name, const std::string& options) {
  static std::map<std::string, std::string> made;
  auto it = made.find(name);
  if (it == made.end()) {
    static const std::string base = temp_dir("pki");
    const std::string dir = base + "/" + name;
    if (run_make_pki(dir, options) != 0) {
      ADD_FAILURE() << "make-pki failed: see " << dir << ".log";
    }
    it = made.emplace(name, dir).first;
  }
  return it->second;
}
/// The vehicle's PKI, one of another CA, and one whose permissions expired in 2020.
const std::string& vehicle_pki() {
  return pki("vehicle", "");
}
const std::string& other_ca_pki() {
  return pki("other-ca", "");
}
const std::string& expired_pki() {
  return pki("expired", "--not-before 2020-01-01T00:00:00 --not-after 2020-01-02T00:00:00");
}

void use_single_host_config() {
  if (std::getenv("EV4WD_TEST_TRACE") == nullptr) {
    setenv("CYCLONEDDS_URI", (std::string("file://") + EV4WD_CYCLONEDDS_DIR + "/single-host.xml").c_str(), 1);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The PKI script.

TEST(MakePki, RefusesToOverwriteAnExistingPki) {
  const std::string cert = vehicle_pki() + "/allocator/identity.pem";
  const std::string before = file_text(cert);
  ASSERT_FALSE(before.empty());
  EXPECT_EQ(run_make_pki(vehicle_pki(), ""), 2);
  EXPECT_EQ(file_text(cert), before);
  EXPECT_NE(file_text(vehicle_pki() + ".log").find("refusing to overwrite"), std::string::npos);
}

TEST(MakePki, RefusesBadOptionsNamingThem) {
  const std::string base = temp_dir("pki-bad");
  EXPECT_EQ(run_make_pki(base + "/a", "--key dsa"), 2);
  EXPECT_NE(file_text(base + "/a.log").find("--key"), std::string::npos);
  EXPECT_EQ(run_make_pki(base + "/b", "--not-before 2030-01-01T00:00:00 --not-after 2029-01-01T00:00:00"), 2);
  EXPECT_NE(file_text(base + "/b.log").find("--not-before"), std::string::npos);
  EXPECT_FALSE(fs::exists(base + "/a/ca"));
}

TEST(MakePki, KeysArePrivateAndEveryRoleHasItsDocuments) {
  for (const char* role : {"wheel-fl", "wheel-fr", "wheel-rl", "wheel-rr", "wheels", "allocator", "plant", "motion",
                           "recorder", "launcher", "spy"}) {
    const SecurityFiles f = security_files(vehicle_pki(), role);
    EXPECT_EQ(fs::status(f.private_key).permissions() & (fs::perms::group_all | fs::perms::others_all), fs::perms::none)
        << role;
    EXPECT_NE(file_text(vehicle_pki() + "/" + role + "/permissions.p7s").find("CN=" + std::string(role) + ",O=ev4wd"),
              std::string::npos);
  }
  EXPECT_THROW(static_cast<void>(security_files(vehicle_pki(), "intruder")), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------------
// WheelState's wheel partitions (common/dds/qos.hpp), unsecured: what the permissions build on.

TEST(WheelStatePartitions, AWriterSpeaksForTheWheelsItNamesOnly) {
  use_single_host_config();
  Participant p(private_domain());
  Topic<ev4wd_WheelState> topic(p, Clock::kLockstep);
  Reader<ev4wd_WheelState> reader(p, topic);
  WheelWriters writers(reader);
  Writer<ev4wd_WheelState> fl(p, topic, svc::wheel_identity(0));
  Writer<ev4wd_WheelState> hosted(p, topic, "wheel=fl,fr,rl,rr");
  Writer<ev4wd_WheelState> anonymous(p, topic);
  for (auto t0 = std::chrono::steady_clock::now(); fl.matched_readers() < 1 || hosted.matched_readers() < 1;) {
    ASSERT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(anonymous.matched_readers(), 0) << "a WheelState writer naming no wheel reaches no reader";
  EXPECT_EQ(writers.wheels_of(fl.instance_handle()), 0b0001U);
  EXPECT_EQ(writers.wheels_of(hosted.instance_handle()), 0b1111U);
  EXPECT_TRUE(writers.speaks_for(fl.instance_handle(), 0));
  EXPECT_FALSE(writers.speaks_for(fl.instance_handle(), 3));
  EXPECT_TRUE(writers.speaks_for(hosted.instance_handle(), 3));
  EXPECT_FALSE(writers.speaks_for(anonymous.instance_handle(), 0)) << "not matched: unknown";
  EXPECT_EQ(wheels_of_identity("wheel=rl"), 0b0100U);
  EXPECT_EQ(wheels_of_identity("wheel=fl,xx"), 0U);
  EXPECT_EQ(wheels_of_identity("allocator"), 0U);
}

// ---------------------------------------------------------------------------------------------------------------
// A secured lockstep run reproduces ev4wd-sim (as the plain one does: tests/services/test_lockstep_equality.cpp).

void secured_lockstep_reproduces_the_simulator(const std::string& strategy, bool hosted) {
  const std::string dir = temp_dir("secured-" + strategy + (hosted ? "-hosted" : ""));
  const std::string duration = "2";
  {
    ProcessGroup sim({bin("ev4wd-sim"), "--scenario", "accel-lanechange-decel", "--strategy", strategy, "--duration",
                      duration, "--no-trace", "--out", dir + "/sim"},
                     dir + "/sim.log");
    ASSERT_EQ(sim.wait(std::chrono::seconds(120)), 0);
  }
  std::vector<std::string> args =
      launcher_args("lockstep", "accel-lanechange-decel", strategy, duration, dir + "/up", "single-host-batch.xml");
  args.insert(args.end(), {"--no-trace", "--timeout", "150", "--secure", vehicle_pki()});
  if (hosted) {
    args.emplace_back("--hosted-wheels");
  }
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir << "/up.log and " << dir << "/up/logs";
  const nlohmann::json sim = read_json(dir + "/sim/summary.json");
  const nlohmann::json secured = read_json(dir + "/up/summary.json");
  EXPECT_TRUE(secured["security"]["secured"].get<bool>());
  EXPECT_EQ(secured["security"]["wheel_topic_protection"], "SIGN");
  EXPECT_TRUE(secured["recorder"]["complete"].get<bool>());
  EXPECT_EQ(secured["recorder"]["samples_lost"].get<int>(), 0);
  std::map<std::string, nlohmann::json> a, b;
  flatten(sim, "", a);
  flatten(secured, "", b);
  int compared = 0;
  for (const auto& [k, v] : a) {
    const bool timing = k == "wall_s" || k == "realtime_factor" || k.rfind("solve_time_us", 0) == 0 || k == "mode" ||
                        k.rfind("launcher", 0) == 0 || k.rfind("recorder", 0) == 0;
    if (timing) {
      continue;
    }
    ASSERT_TRUE(b.count(k)) << k << " missing in the secured summary";
    if (v.is_number()) {
      EXPECT_LE(std::abs(v.get<double>() - b[k].get<double>()), 1e-9 * std::max(1.0, std::abs(v.get<double>()))) << k;
      ++compared;
    } else {
      EXPECT_EQ(v, b[k]) << k;
    }
  }
  EXPECT_GT(compared, 40);
}

TEST(SecuredLockstep, ReproducesTheSimulator) {
  secured_lockstep_reproduces_the_simulator("static-qp", false);
}

TEST(SecuredLockstep, HostedWheelsReproduceTheSimulator) {
  secured_lockstep_reproduces_the_simulator("even", true);
}

TEST(SecuredLockstep, ADomainTheGovernanceCannotNameIsRefusedBeforeAnythingStarts) {
  const std::string dir = temp_dir("secured-domain");
  ProcessGroup up({bin("ev4wd-launch"), "--bin-dir", EV4WD_BIN_DIR, "--secure", vehicle_pki(), "--domain", "231",
                   "--out", dir + "/up"},
                  dir + "/up.log");
  EXPECT_EQ(up.wait(std::chrono::seconds(30)), 2);
  EXPECT_NE(file_text(dir + "/up.log").find("out of range 0..230"), std::string::npos) << file_text(dir + "/up.log");
}

TEST(SecuredLockstep, AServiceWithExpiredPermissionsIsRefusedAtStartUp) {
  const std::string dir = temp_dir("expired-service");
  ProcessGroup motion({bin("ev4wd-motion"), "--domain", std::to_string(private_domain()), "--security", expired_pki(),
                       "--log-file", dir + "/motion.log"},
                      dir + "/motion.console");
  EXPECT_EQ(motion.wait(std::chrono::seconds(30)), 1);
  EXPECT_NE(file_text(dir + "/motion.log").find("DDS Security refused identity motion"), std::string::npos)
      << file_text(dir + "/motion.log");
}

// ---------------------------------------------------------------------------------------------------------------
// Attacks on a whole real-time run (the launcher starts every service; the attacker is this test process). Cyclone
// 0.10's access control holds one set of permissions per process and domain, so every identity of these tests is a
// process of its own: the services, and one attacker here.

/// The publications of user topics ("ev4wd_...") of other participants that `reader` (on DCPSPublication) holds.
int ev4wd_publications_seen(const Participant& p, dds_entity_t reader) {
  dds_guid_t own{};
  if (dds_get_guid(p.handle(), &own) < 0) {
    return -1;
  }
  std::array<void*, 64> samples{};
  std::array<dds_sample_info_t, 64> infos{};
  const dds_return_t n = dds_read(reader, samples.data(), infos.data(), samples.size(), samples.size());
  int seen = 0;
  for (dds_return_t i = 0; i < n; ++i) {
    const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[static_cast<std::size_t>(i)]);
    const bool mine = std::memcmp(e->participant_key.v, own.v, sizeof(own.v)) == 0;
    seen += infos[static_cast<std::size_t>(i)].valid_data && !mine &&
            std::string_view(e->topic_name).rfind("ev4wd_", 0) == 0;
  }
  if (n > 0) {
    dds_return_loan(reader, samples.data(), n);
  }
  return seen;
}

struct Attack {
  std::string ws_identity = "wheel=fl";  ///< the fake WheelState writer's identity (and so its partition)
  std::uint16_t ws_wheel = 0;            ///< the wheel its fake states name
};

struct AttackResult {
  std::uint64_t commands_written = 0;  // rogue "allocator" commands to fl (500 N m)
  std::uint64_t states_written = 0;    // fake WheelStates (500 N m)
  bool command_writer = false;         // DDS Security let the attacker create them at all
  bool state_writer = false;
  int command_matched = 0;  // the most readers each rogue writer ever matched
  int state_matched = 0;
  int publications_seen = 0;  // ev4wd_ publications the attacker's participant discovered
  nlohmann::json summary;
  std::string dir;
};

/// A 2 s real-time run of the whole system (secured with `pki`, plain if empty) while `attacker` floods wheel fl's
/// command topic with 500 N m as "allocator" and publishes fake 500 N m WheelStates, from the start to the end.
void run_under_attack(const std::string& name, const std::string& pki, std::unique_ptr<Participant> attacker,
                      const Attack& a, AttackResult& r) {
  r.dir = temp_dir(name);
  ASSERT_TRUE(attacker);
  std::optional<Topic<ev4wd_WheelCommand>> cmd_topic;
  std::optional<Writer<ev4wd_WheelCommand>> cmd;
  std::optional<Topic<ev4wd_WheelState>> ws_topic;
  std::optional<Writer<ev4wd_WheelState>> ws;
  try {
    cmd_topic.emplace(*attacker, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                      svc::wheel_command_topic_name(0).c_str());
    cmd.emplace(*attacker, *cmd_topic, "allocator");
  } catch (const DdsError&) {
    cmd.reset();  // its own access control refuses: the permissions do not allow it
  }
  try {
    ws_topic.emplace(*attacker, Clock::kRealtime);
    ws.emplace(*attacker, *ws_topic, a.ws_identity);
  } catch (const DdsError&) {
    ws.reset();
  }
  r.command_writer = cmd.has_value();
  r.state_writer = ws.has_value();
  const Entity publications(dds_create_reader(attacker->handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr));
  ASSERT_TRUE(publications.valid());
  std::vector<std::string> args =
      launcher_args("realtime", "accel-lanechange-decel", "even", "2", r.dir + "/up", "single-host.xml");
  args.insert(args.end(), {"--no-trace", "--timeout", "90"});
  if (!pki.empty()) {
    args.insert(args.end(), {"--secure", pki});
  }
  ProcessGroup up(args, r.dir + "/up.log");
  std::atomic<bool> stop{false};
  std::thread flood([&] {
    ev4wd_WheelCommand c{};
    c.wheel = 0;
    c.mode = ev4wd_MODE_TORQUE;
    c.torque_nm = 500.0;
    ev4wd_WheelState s{};
    s.wheel = a.ws_wheel;
    s.torque_nm = 500.0;
    s.torque_max_nm = 500.0;
    std::uint64_t rounds = 0;
    while (!stop.load()) {
      for (int i = 0; cmd && i < 5; ++i) {
        c.step = r.commands_written;
        r.commands_written += cmd->write(c) >= 0 ? 1 : 0;
      }
      if (ws) {
        s.step = r.states_written;
        s.stamp_ns = svc::now_ns();
        r.states_written += ws->write(s) >= 0 ? 1 : 0;
      }
      r.command_matched = std::max<int>(r.command_matched, cmd ? cmd->matched_readers() : 0);
      r.state_matched = std::max<int>(r.state_matched, ws ? ws->matched_readers() : 0);
      if (++rounds % 500 == 0) {
        r.publications_seen = std::max(r.publications_seen, ev4wd_publications_seen(*attacker, publications.handle()));
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  const int rc = up.wait(std::chrono::seconds(120));
  stop = true;
  flood.join();
  ASSERT_EQ(rc, 0) << "see " << r.dir << "/up.log";
  r.summary = read_json(r.dir + "/up/summary.json");
}

/// What the wheel fl took: commands taken per real-time step, and of them not from the allocator.
double commands_per_step(const AttackResult& r) {
  const nlohmann::json& w = r.summary["realtime"]["wheels"]["fl"];
  return w["commands"]["taken"].get<double>() / std::max(1.0, w["steps"].get<double>());
}

void expect_refused(const AttackResult& r) {
  EXPECT_TRUE(r.summary["security"]["secured"].get<bool>());
  EXPECT_EQ(r.command_matched, 0) << "the rogue allocator matched a reader";
  EXPECT_EQ(r.state_matched, 0) << "the fake WheelState writer matched a reader";
  EXPECT_EQ(r.publications_seen, 0) << "the attacker discovered the vehicle's topics";
  // The allocator sends about one command per step; the flood would be 25 per step.
  EXPECT_LT(commands_per_step(r), 1.5) << "see " << r.dir;
  EXPECT_GT(commands_per_step(r), 0.5) << "see " << r.dir;
  EXPECT_EQ(r.summary["realtime"]["wheels"]["fl"]["commands"]["not_from_allocator"].get<int>(), 0);
}

// The threat without security, and the control of the tests below (their assertions fail here): the rogue
// "allocator" and the fake WheelState writer match, the wheel takes the flood, the attacker sees every topic.
TEST(SecuredRun, UnsecuredRunObeysARogueAllocator) {
  use_single_host_config();
  AttackResult r;
  run_under_attack("attack-plain", "", std::make_unique<Participant>(private_domain()), Attack{}, r);
  if (HasFatalFailure()) {
    return;
  }
  EXPECT_FALSE(r.summary["security"]["secured"].get<bool>());
  EXPECT_GE(r.command_matched, 1);
  EXPECT_GE(r.state_matched, 1);
  EXPECT_GT(r.publications_seen, 0);
  EXPECT_GT(commands_per_step(r), 2.0) << "see " << r.dir;  // the allocator sends one per step
}

TEST(SecuredRun, UnauthenticatedParticipantNeitherDiscoversNorCommands) {
  use_single_host_config();
  AttackResult r;
  run_under_attack("attack-unauthenticated", vehicle_pki(), std::make_unique<Participant>(private_domain()), Attack{},
                   r);
  if (HasFatalFailure()) {
    return;
  }
  EXPECT_TRUE(r.command_writer && r.state_writer);
  expect_refused(r);
}

TEST(SecuredRun, ParticipantOfAnotherCaIsRefused) {
  use_single_host_config();
  AttackResult r;
  run_under_attack("attack-other-ca", vehicle_pki(),
                   std::make_unique<Participant>(make_participant(private_domain(), other_ca_pki(), "allocator")),
                   Attack{}, r);
  if (HasFatalFailure()) {
    return;
  }
  EXPECT_TRUE(r.command_writer) << "its own CA's permissions allow it what the allocator may";
  EXPECT_FALSE(r.state_writer) << "the allocator's permissions do not include WheelState";
  expect_refused(r);
}

// The spy's genuine certificate with forged permissions (the allocator's grant, renamed to the spy and signed by a
// permissions CA of the attacker's own, which its participant is configured to trust): its own access control lets
// it write wheel fl's command topic, and the vehicle's participants refuse it, because its permissions are not
// signed by the vehicle's permissions CA. What the vehicle enforces does not rest on the attacker's plugins.
TEST(SecuredRun, TheSpysCertificateWithForgedPermissionsIsRefused) {
  use_single_host_config();
  const std::string forged = temp_dir("forged-pki");
  fs::create_directories(forged + "/ca");
  fs::create_directories(forged + "/spy");
  fs::copy_file(vehicle_pki() + "/ca/identity_ca.pem", forged + "/ca/identity_ca.pem");
  fs::copy_file(other_ca_pki() + "/ca/permissions_ca.pem", forged + "/ca/permissions_ca.pem");
  fs::copy_file(other_ca_pki() + "/governance.p7s", forged + "/governance.p7s");
  fs::copy_file(vehicle_pki() + "/spy/identity.pem", forged + "/spy/identity.pem");
  fs::copy_file(vehicle_pki() + "/spy/identity.key", forged + "/spy/identity.key");
  std::string grant = file_text(other_ca_pki() + "/allocator/permissions.xml");
  const std::string subject = "CN=allocator,O=ev4wd";
  ASSERT_NE(grant.find(subject), std::string::npos);
  grant.replace(grant.find(subject), subject.size(), "CN=spy,O=ev4wd");
  { std::ofstream(forged + "/spy/permissions.xml") << grant; }
  const std::string sign = "openssl smime -sign -text -in " + forged + "/spy/permissions.xml -out " + forged +
                           "/spy/permissions.p7s -signer " + other_ca_pki() + "/ca/permissions_ca.pem -inkey " +
                           other_ca_pki() + "/ca-private/permissions_ca.key";
  ASSERT_EQ(std::system(sign.c_str()), 0);
  AttackResult r;
  run_under_attack("attack-forged-permissions", vehicle_pki(),
                   std::make_unique<Participant>(make_participant(private_domain(), forged, "spy")), Attack{}, r);
  if (HasFatalFailure()) {
    return;
  }
  EXPECT_TRUE(r.command_writer) << "its own access control trusts the forged grant";
  expect_refused(r);
}

// A genuine wheel identity (rr) may write WheelState, but only in its own partition: its fake states for fl get
// through DDS and every reader drops them (the writer does not write fl's partition); DDS Security refuses it a
// writer in fl's partition and fl's command topic.
TEST(SecuredRun, AWheelCannotPublishAnotherWheelsState) {
  use_single_host_config();
  AttackResult r;
  Attack a;
  a.ws_identity = "wheel=rr";
  a.ws_wheel = 0;
  run_under_attack("attack-wheel-rr", vehicle_pki(),
                   std::make_unique<Participant>(make_participant(private_domain(), vehicle_pki(), "wheel-rr")), a, r);
  if (HasFatalFailure()) {
    return;
  }
  EXPECT_FALSE(r.command_writer) << "wheel-rr may not write fl's command topic";
  ASSERT_TRUE(r.state_writer);
  EXPECT_GE(r.state_matched, 1) << "its own partition is allowed";
  EXPECT_GT(r.summary["recorder"]["samples_rejected"].get<std::uint64_t>(), 100U)
      << "the recorder dropped the fake states";
  EXPECT_NE(file_text(r.dir + "/up/logs/plant.log").find("does not write that wheel's partition"), std::string::npos);
  EXPECT_NE(file_text(r.dir + "/up/logs/allocator.log").find("does not write that wheel's partition"),
            std::string::npos);
  EXPECT_EQ(r.summary["realtime"]["wheels"]["fl"]["commands"]["not_from_allocator"].get<int>(), 0);
}

// The spy with the spy identity sees a secured run; without it, nothing.
TEST(SecuredRun, TheSpyNeedsItsIdentityToSeeASecuredRun) {
  use_single_host_config();
  const std::string dir = temp_dir("secured-spy");
  auto spy = [&](const std::string& name, bool secured) {
    std::vector<std::string> a{bin("ev4wd-spy"),
                               "--domain",
                               std::to_string(private_domain()),
                               "--json",
                               "--interval",
                               "0.2",
                               "--duration",
                               "300",
                               "--output",
                               dir + "/" + name + ".jsonl",
                               "--dds-config",
                               std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml"};
    if (secured) {
      a.insert(a.end(), {"--security", vehicle_pki()});
    }
    return std::make_unique<ProcessGroup>(a, dir + "/" + name + ".log");
  };
  const auto with = spy("with", true);
  const auto without = spy("without", false);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::vector<std::string> args =
      launcher_args("realtime", "accel-lanechange-decel", "even", "2", dir + "/up", "single-host.xml");
  args.insert(args.end(), {"--no-trace", "--timeout", "90", "--secure", vehicle_pki()});
  ProcessGroup up(args, dir + "/up.log");
  ASSERT_EQ(up.wait(std::chrono::seconds(120)), 0) << "see " << dir;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  with->terminate();
  without->terminate();
  ASSERT_EQ(with->wait(std::chrono::seconds(30)), 0) << "see " << dir << "/with.log";
  ASSERT_EQ(without->wait(std::chrono::seconds(30)), 0) << "see " << dir << "/without.log";
  auto states_seen = [&](const std::string& name) {
    std::uint64_t n = 0;
    bool start = false;
    std::ifstream f(dir + "/" + name + ".jsonl");
    for (std::string line; std::getline(f, line);) {
      const nlohmann::json r = nlohmann::json::parse(line);
      n += r["wheels"]["fl"]["samples"].is_number() ? r["wheels"]["fl"]["samples"].get<std::uint64_t>() : 0U;
      for (const auto& c : r["run_control"]["seen"]) {
        start = start || c["command"] == "RUN_START";
      }
    }
    return std::make_pair(n, start);
  };
  const auto [n_with, start_with] = states_seen("with");
  const auto [n_without, start_without] = states_seen("without");
  EXPECT_GT(n_with, 1000U) << "the spy identity reads fl's states";
  EXPECT_TRUE(start_with);
  EXPECT_EQ(n_without, 0U) << "an unauthenticated spy sees nothing";
  EXPECT_FALSE(start_without);
}

// ---------------------------------------------------------------------------------------------------------------
// Least privilege where an entity is made (one identity per test: see above).

TEST(SecuredPermissions, TheSpyReadsEverythingAndPublishesNothing) {
  use_single_host_config();
  Participant spy = make_participant(private_domain(), vehicle_pki(), "spy");
  for (std::size_t w = 0; w < kWheels; ++w) {
    Topic<ev4wd_WheelCommand> t(spy, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                svc::wheel_command_topic_name(w).c_str());
    EXPECT_THROW(Writer<ev4wd_WheelCommand>(spy, t, "allocator"), DdsError) << kWheelNames[w];
    EXPECT_NO_THROW(Reader<ev4wd_WheelCommand>(spy, t));
  }
  Topic<ev4wd_WheelState> ws(spy, Clock::kRealtime);
  EXPECT_THROW(Writer<ev4wd_WheelState>(spy, ws, "wheel=fl"), DdsError);
  EXPECT_NO_THROW(Reader<ev4wd_WheelState>(spy, ws));
  Topic<ev4wd_VehicleState> vs(spy, Clock::kRealtime);
  EXPECT_THROW(Writer<ev4wd_VehicleState>(spy, vs, "plant"), DdsError);
  EXPECT_NO_THROW(Reader<ev4wd_VehicleState>(spy, vs));
  Topic<ev4wd_RunControl> run(spy, Clock::kRealtime);
  EXPECT_THROW(Writer<ev4wd_RunControl>(spy, run, "launcher"), DdsError);
  EXPECT_NO_THROW(Reader<ev4wd_RunControl>(spy, run));
}

TEST(SecuredPermissions, OnlyThePlantPublishesVehicleStateAndOnlyTheAllocatorCommands) {
  use_single_host_config();
  {
    Participant motion = make_participant(private_domain(), vehicle_pki(), "motion");
    Topic<ev4wd_VehicleState> vs(motion, Clock::kRealtime);
    EXPECT_THROW(Writer<ev4wd_VehicleState>(motion, vs, "plant"), DdsError);
    EXPECT_THROW(Topic<ev4wd_WheelCommand>(motion, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                           svc::wheel_command_topic_name(0).c_str()),
                 DdsError);
  }
  {
    Participant plant = make_participant(private_domain(), vehicle_pki(), "plant");
    Topic<ev4wd_VehicleState> vs(plant, Clock::kRealtime);
    EXPECT_NO_THROW(Writer<ev4wd_VehicleState>(plant, vs, "plant"));
  }
  {
    Participant allocator = make_participant(private_domain(), vehicle_pki(), "allocator");
    for (std::size_t w = 0; w < kWheels; ++w) {
      Topic<ev4wd_WheelCommand> t(allocator, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                  svc::wheel_command_topic_name(w).c_str());
      EXPECT_NO_THROW(Writer<ev4wd_WheelCommand>(allocator, t, "allocator"));
    }
    Topic<ev4wd_WheelState> ws(allocator, Clock::kRealtime);
    EXPECT_THROW(Writer<ev4wd_WheelState>(allocator, ws, "wheel=fl"), DdsError);
  }
}

TEST(SecuredPermissions, AWheelWritesOnlyItsOwnStatePartitionAndReadsOnlyItsOwnCommands) {
  use_single_host_config();
  Participant fl = make_participant(private_domain(), vehicle_pki(), "wheel-fl");
  Topic<ev4wd_WheelState> ws(fl, Clock::kRealtime);
  EXPECT_NO_THROW(Writer<ev4wd_WheelState>(fl, ws, svc::wheel_identity(0)));
  for (std::size_t w = 1; w < kWheels; ++w) {
    EXPECT_THROW(Writer<ev4wd_WheelState>(fl, ws, svc::wheel_identity(w)), DdsError) << kWheelNames[w];
    EXPECT_THROW(Topic<ev4wd_WheelCommand>(fl, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                           svc::wheel_command_topic_name(w).c_str()),
                 DdsError)
        << kWheelNames[w];
  }
  EXPECT_THROW(Writer<ev4wd_WheelState>(fl, ws, "wheel=fl,fr,rl,rr"), DdsError);
  Topic<ev4wd_WheelCommand> own(fl, qos_spec(TopicKind::kWheelCommand, Clock::kRealtime),
                                svc::wheel_command_topic_name(0).c_str());
  EXPECT_NO_THROW(Reader<ev4wd_WheelCommand>(fl, own));
  EXPECT_THROW(Writer<ev4wd_WheelCommand>(fl, own, "allocator"), DdsError);
}

TEST(SecuredPermissions, ExpiredPermissionsAreRefused) {
  use_single_host_config();
  EXPECT_THROW(static_cast<void>(make_participant(private_domain(), expired_pki(), "allocator")), DdsError);
  // The same identity with valid permissions is accepted (the refusal is the dates').
  EXPECT_NO_THROW(static_cast<void>(make_participant(private_domain(), vehicle_pki(), "allocator")));
}

}  // namespace

// ev4wd-launch (run it as deploy/ev4wd-up): starts the whole vehicle (four wheels, or the wheels hosted in one
// process; allocator, plant, motion, recorder), waits for discovery (every service READY on ServiceStatus), sends
// RUN_START, waits until the recorder is DONE, stops every process by PID (SIGTERM, then SIGKILL after a
// timeout), reaps them and exits non-zero if any failed. The recorder writes OUT/summary.json, the same summary
// as ev4wd-sim; the launcher adds its own block ("launcher", and "realtime" in real-time mode). Logs per process
// in OUT/logs/. Fault injection: --kill-wheel W@T sends SIGKILL to wheel W's process at T s of the run
// (summary.json "fault_injection", docs/services.md). --attach: the services run already (systemd units, other
// hosts): the launcher starts and stops none of them, it only runs the barrier, RUN_START, the watchdogs and RUN_STOP,
// and completes the recorder's summary (docs/deploy.md).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "alloc/strategy.hpp"
#include "rt/loop_budget.hpp"
#include "runtime/shell.hpp"
#include "sim/summary.hpp"

extern char** environ;

namespace {

using namespace ev4wd;
using namespace ev4wd::svc;
namespace fs = std::filesystem;

struct Child {
  std::string name;
  std::vector<std::string> argv;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
  bool killed = false;     // needed SIGKILL
  bool injected = false;   // killed on purpose (--kill-wheel): its death is the experiment, not a failure
  bool tolerated = false;  // a wheel that exited on its own in a real-time run: the run goes on without it
  int64_t exited_ns = 0;   // when the launcher saw it exit during the run (tolerated exits)
};

/// --kill-wheel W@T: SIGKILL to wheel W's process at T seconds of the run.
struct Kill {
  std::size_t wheel = 0;
  double at_s = 0.0;
  std::size_t child = 0;  // index into the children
  bool done = false;
  int64_t killed_ns = 0;
};

Kill parse_kill(const std::string& text) {
  const std::size_t at = text.find('@');
  const std::string name = text.substr(0, at);
  Kill k;
  bool found = false;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (name == kWheelNames[w]) {
      k.wheel = w;
      found = true;
    }
  }
  std::size_t used = 0;
  try {
    k.at_s = at == std::string::npos ? -1.0 : std::stod(text.substr(at + 1), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (!found || at == std::string::npos || used == 0 || at + 1 + used != text.size() || !(k.at_s >= 0.0)) {
    throw std::invalid_argument("--kill-wheel '" + text + "': expected WHEEL@SECONDS, e.g. rl@2.0 (fl, fr, rl, rr)");
  }
  return k;
}

bool spawn(Child& c, const std::string& log_path) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (auto& a : c.argv) {
    args.push_back(a.data());
  }
  args.push_back(nullptr);
  const int rc = posix_spawn(&c.pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    spdlog::error("cannot start {}: {}", c.argv[0], std::strerror(rc));
    c.pid = -1;
    return false;
  }
  return true;
}

/// Reaps whoever exited; returns the index of a child that exited unexpectedly (first seen; a child killed by
/// --kill-wheel is expected to exit), or -1.
int reap(std::vector<Child>& children) {
  int gone = -1;
  for (std::size_t i = 0; i < children.size(); ++i) {
    Child& c = children[i];
    if (c.pid > 0 && !c.exited) {
      int st = 0;
      if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
        c.exited = true;
        c.status = st;
        if (!c.injected) {
          gone = static_cast<int>(i);
          break;  // one at a time: the caller decides for each
        }
      }
    }
  }
  return gone;
}

bool child_ok(const Child& c) {
  return c.exited && !c.killed && WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
}

std::string describe(const Child& c) {
  if (!c.exited) {
    return "running";
  }
  if (c.killed) {
    return "killed (SIGKILL after timeout)";
  }
  if (c.injected && WIFSIGNALED(c.status) && WTERMSIG(c.status) == SIGKILL) {
    return "killed by fault injection (--kill-wheel)";
  }
  if (WIFEXITED(c.status)) {
    return "exit " + std::to_string(WEXITSTATUS(c.status));
  }
  return std::string("signal ") + strsignal(WTERMSIG(c.status));
}

void stop_all(std::vector<Child>& children, double grace_s) {
  for (Child& c : children) {
    if (c.pid > 0 && !c.exited) {
      kill(c.pid, SIGTERM);
      kill(c.pid, SIGCONT);  // a stopped (hung) process handles SIGTERM only once it runs again
    }
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
  while (std::chrono::steady_clock::now() < end) {
    reap(children);
    bool all = true;
    for (const Child& c : children) {
      all = all && (c.pid <= 0 || c.exited);
    }
    if (all) {
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (Child& c : children) {
    if (c.pid > 0 && !c.exited) {
      spdlog::error("{} (pid {}) did not stop within {:.0f} s: SIGKILL", c.name, c.pid, grace_s);
      kill(c.pid, SIGKILL);
      int st = 0;
      waitpid(c.pid, &st, 0);
      c.exited = true;
      c.status = st;
      c.killed = true;
    }
  }
}

/// Real time: the steps where the record's energy balance broke (recorder.energy_balance_worst_steps) and the own
/// stalls of any service there (realtime.own_stalls: from the last tick before the gap to the end of its catch-up),
/// added to each of those bins ("own_stalls": [{service, gap_ms, step_before, step_resumed}]) and, when the record
/// is incomplete, named in its warning.
void name_stalls_where_the_balance_broke(nlohmann::json& j) {
  if (!j.contains("recorder") || !j["recorder"].contains("energy_balance_worst_steps") ||
      !j["realtime"].contains("own_stalls")) {
    return;
  }
  std::string named;
  for (auto& bin : j["recorder"]["energy_balance_worst_steps"]) {
    const std::uint64_t first = bin["first_step"].get<std::uint64_t>();
    const std::uint64_t last = bin["last_step"].get<std::uint64_t>();
    nlohmann::json here = nlohmann::json::array();
    for (const auto& [service, o] : j["realtime"]["own_stalls"].items()) {
      for (const auto& st : o["stalls"]) {
        const std::uint64_t a = st["step_before"].get<std::uint64_t>();
        const std::uint64_t b = st["caught_up_step"].is_number() ? st["caught_up_step"].get<std::uint64_t>()
                                                                 : st["step_resumed"].get<std::uint64_t>();
        if (a <= last && b >= first) {
          here.push_back({{"service", service},
                          {"gap_ms", st["gap_ms"]},
                          {"step_before", st["step_before"]},
                          {"step_resumed", st["step_resumed"]}});
          named += fmt::format("{}{} {:.1f} ms at steps {}-{}", named.empty() ? "" : ", ", service,
                               st["gap_ms"].get<double>(), a, st["step_resumed"].get<std::uint64_t>());
        }
      }
    }
    bin["own_stalls"] = here;
  }
  if (j.contains("warning") && j["warning"].is_string() && !named.empty()) {
    j["warning"] = j["warning"].get<std::string>() + "; own stalls of services in those steps: " + named;
  }
}

/// summary.json "fault_injection" (docs/summary-json.md): per kill when it happened, when the allocator left the
/// wheel out of the allocation and declared it lost (its own stamps, same CLOCK_MONOTONIC), how many steps ran with
/// how many wheels.
nlohmann::json fault_injection_json(const std::vector<Kill>& kills, const std::vector<Child>& children,
                                    const nlohmann::json& losses, const nlohmann::json& summary, int64_t epoch_ns,
                                    double ts_s, bool lock, bool others_ok, const std::string& lockstep_fault) {
  auto t_of = [&](int64_t ns) { return static_cast<double>(ns - epoch_ns) * 1e-9; };
  nlohmann::json out;
  out["kills"] = nlohmann::json::array();
  for (const Kill& k : kills) {
    const std::string w(kWheelNames[k.wheel]);
    const Child& c = children[k.child];
    nlohmann::json e = {{"wheel", w}, {"process", c.name}, {"pid", c.pid}, {"at_s", k.at_s}, {"done", k.done}};
    if (k.done) {
      e["killed_at_s"] = t_of(k.killed_ns);  // lockstep: wall seconds after RUN_START (steps do not follow time)
      if (!lock) {
        e["killed_at_step"] = static_cast<std::uint64_t>(std::max(0.0, std::floor(t_of(k.killed_ns) / ts_s)));
      }
      e["exit"] = describe(c);
    }
    const nlohmann::json* a = nullptr;
    if (losses.contains("wheels") && losses["wheels"].contains(w)) {
      a = &losses["wheels"][w];
    }
    if (a != nullptr && k.done) {
      e["declared_dead"] = a->contains("lost_step");
      if (a->contains("lost_step")) {
        const int64_t ns = (*a)["lost_stamp_ns"].get<int64_t>();
        e["declared_dead_at_step"] = (*a)["lost_step"];
        e["declared_dead_at_s"] = t_of(ns);
        e["detection_latency_ms"] = static_cast<double>(ns - k.killed_ns) * 1e-6;
      }
      if (a->contains("excluded_since_step")) {
        const int64_t ns = (*a)["excluded_since_stamp_ns"].get<int64_t>();
        e["excluded_at_step"] = (*a)["excluded_since_step"];
        e["excluded_at_s"] = t_of(ns);
        e["exclusion_latency_ms"] = static_cast<double>(ns - k.killed_ns) * 1e-6;
      }
      e["alive_at_end"] = (*a)["alive_at_end"];
      e["allocated_at_end"] = (*a)["allocated_at_end"];
      e["steps_excluded"] = (*a)["ticks_excluded"];
    }
    if (summary.contains("recorder") && summary["recorder"].contains("wheel_steps_lost") &&
        summary["recorder"]["wheel_steps_lost"].contains(w)) {
      e["steps_recorded_without_it"] = summary["recorder"]["wheel_steps_lost"][w]["steps"];
    }
    out["kills"].push_back(e);
  }
  if (losses.contains("ticks_by_wheels_allocated")) {
    out["steps_by_wheels_allocated"] = losses["ticks_by_wheels_allocated"];
    out["steps_with_3_wheels"] = losses["ticks_by_wheels_allocated"]["3"];
  }
  out["others_exited_cleanly"] = others_ok;
  if (!lockstep_fault.empty()) {
    out["lockstep_fault"] = lockstep_fault;
  }
  return out;
}

/// The scheduler state of a process from /proc (R running, S sleeping, T stopped, t traced, Z zombie...), '?' if
/// unknown.
char process_state(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(f, line);
  const std::size_t paren = line.rfind(')');
  return paren == std::string::npos || paren + 2 >= line.size() ? '?' : line[paren + 2];
}

/// Another ev4wd system on the domain: writers of ev4wd_ServiceStatus (its services) or of ev4wd_RunControl from a
/// launcher that started before this one (USER_DATA "launcher t=NS", CLOCK_MONOTONIC), in other participants, as
/// discovered within `wait`. A passive monitor (the spy, a foreign subscriber) has readers only and does not count.
struct DomainUse {
  int service_writers = 0;
  int launchers = 0;
  [[nodiscard]] bool busy() const { return service_writers > 0 || launchers > 0; }
};

/// With `launchers_only` (attached to running services) only another launcher counts.
DomainUse probe_domain(const dds::Participant& participant, int64_t my_start_ns, std::chrono::milliseconds wait,
                       bool launchers_only) {
  DomainUse use;
  dds_guid_t self{};
  if (dds_get_guid(participant.handle(), &self) < 0) {
    return use;
  }
  const dds::Entity reader(
      dds::check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                 "dds_create_reader(DCPSPublication)"));
  std::set<std::string> seen;
  const auto end = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < end && !(launchers_only ? use.launchers > 0 : use.busy())) {
    constexpr std::size_t kMax = 32;
    std::array<void*, kMax> samples{};
    std::array<dds_sample_info_t, kMax> infos{};
    const dds_return_t n = dds_take(reader.handle(), samples.data(), infos.data(), kMax, kMax);
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[static_cast<std::size_t>(i)]);
      if (!infos[static_cast<std::size_t>(i)].valid_data || std::memcmp(&e->participant_key, &self, sizeof self) == 0 ||
          e->topic_name == nullptr) {
        continue;
      }
      const std::string topic = e->topic_name;
      const std::string id(reinterpret_cast<const char*>(e->key.v), sizeof e->key.v);
      if (!seen.insert(id).second) {
        continue;
      }
      if (topic == dds::TopicTraits<ev4wd_ServiceStatus>::kName) {
        ++use.service_writers;
      } else if (topic == dds::TopicTraits<ev4wd_RunControl>::kName) {
        void* ud = nullptr;
        std::size_t sz = 0;
        long long t = 0;
        if (e->qos != nullptr && dds_qget_userdata(e->qos, &ud, &sz) && ud != nullptr) {
          const std::string text(static_cast<const char*>(ud), sz);
          dds_free(ud);
          const std::size_t at = text.find("t=");
          t = at == std::string::npos ? 0 : std::atoll(text.c_str() + at + 2);
        }
        use.launchers += t < my_start_ns ? 1 : 0;  // of two launchers started at once, the later one yields
      }
    }
    if (n > 0) {
      dds_return_loan(reader.handle(), samples.data(), n);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return use;
}

/// The launcher's own DDS entities on the domain of the run.
struct Control {
  dds::Participant participant;
  dds::Topic<ev4wd_ServiceStatus> status_topic;
  dds::Topic<ev4wd_RunControl> run_topic;
  dds::Reader<ev4wd_ServiceStatus> status_reader;
  dds::Writer<ev4wd_RunControl> run_writer;
  Control(int domain, const std::string& security_dir, dds::Clock clock, int64_t start_ns)
      : participant(dds::make_participant(domain, security_dir, "launcher")),
        status_topic(participant, clock),
        run_topic(participant, clock),
        status_reader(participant, status_topic),
        run_writer(participant, run_topic, fmt::format("launcher pid={} t={}", getpid(), start_ns)) {}
};

/// The largest domain id a governance document can name in Cyclone 0.10 (its parser refuses more).
constexpr int kMaxSecuredDomainId = 230;

/// summary.json "security" (docs/summary-json.md): whether the run was secured, and the protection its governance
/// document (the signed one every participant loaded) gives the wheel topics.
nlohmann::json security_json(const std::string& dir) {
  if (dir.empty()) {
    return {{"secured", false}, {"pki", nullptr}, {"wheel_topic_protection", nullptr}};
  }
  std::ifstream f(dir + "/governance.p7s");
  std::string text;
  for (std::string line; std::getline(f, line);) {
    text += line;
  }
  std::string protection = "unknown";
  const std::size_t rule = text.find("<topic_expression>ev4wd_WheelState</topic_expression>");
  const std::string open = "<metadata_protection_kind>";
  const std::size_t at = rule == std::string::npos ? rule : text.find(open, rule);
  if (at != std::string::npos) {
    const std::size_t end = text.find('<', at + open.size());
    protection = text.substr(at + open.size(), end == std::string::npos ? 0 : end - at - open.size());
  }
  return {{"secured", true}, {"pki", dir}, {"wheel_topic_protection", protection}};
}

std::string key(ev4wd_ServiceRole role, std::uint16_t index) {
  static const char* names[] = {"plant", "motion", "allocator", "wheel", "tool"};
  return std::string(names[role]) + "/" + std::to_string(index);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-up: run one scenario on the distributed system (all services as processes over DDS)"};
  ServiceOptions o;
  o.domain_id = -1;
  std::string out_dir = "out";
  bool hosted = false;
  bool one_writer = false;
  bool no_recorder = false;
  std::string bin_dir;
  std::string dds_config;
  double timeout_s = 0.0;
  double stop_grace_s = 5.0;
  bool no_trace = false;
  bool print = false;
  int trace_every = 10;
  std::vector<std::string> kill_texts;
  double hang_timeout_s = 0.2;
  double progress_timeout_s = 10.0;
  bool attach = false;
  std::string degraded_policy = "mz-first";
  std::string roudi_exe = "iox-roudi";
  std::string roudi_config_out;
  bool hold_roudi = false;
  app.add_option("--scenario", o.scenario, "built-in maneuver name or drive-cycle CSV")->capture_default_str();
  app.add_option("--strategy", o.strategy, "allocation strategy")->capture_default_str();
  app.add_option("--vehicle", o.vehicle, "vehicle preset or YAML file (default: the scenario's)");
  app.add_option("--out", out_dir, "output folder: summary.json, trace.csv, logs/")->capture_default_str();
  app.add_option("--mode", o.mode, "lockstep or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--duration", o.duration_s, "run only the first S seconds of the maneuver (0: all)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--hosted-wheels", hosted,
               "host the four wheels in one ev4wd-wheel process (one writer and identity per wheel; fast lockstep)");
  app.add_flag("--one-writer", one_writer,
               "with --hosted-wheels: one keyed WheelState writer for the four wheels (one packet per reader)");
  app.add_flag("--no-recorder", no_recorder,
               "benchmark only: run without the recorder (no summary.json; done when the plant is done)");
  app.add_option(
      "--domain", o.domain_id,
      "DDS domain id, 0..232 (default: the first of 100..199 from 100 + pid % 100 where no other system is live)");
  app.add_option("--dds-config", dds_config,
                 "Cyclone XML (default: $CYCLONEDDS_URI, else deploy/cyclonedds/single-host-batch.xml in lockstep, "
                 "single-host.xml in real time)");
  app.add_option("--secure", o.security_dir,
                 "DDS Security: run every process authenticated with the PKI in DIR (deploy/security/make-pki): "
                 "each gets only its role's permissions, unauthenticated participants are refused (docs/security.md)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--bin-dir", bin_dir, "where the service executables are (default: next to this one)");
  app.add_option("--timeout", timeout_s,
                 "give up after S seconds of run (default: 900 lockstep, duration+60 realtime)");
  app.add_option("--stop-grace", stop_grace_s, "seconds between SIGTERM and SIGKILL")->capture_default_str();
  app.add_option("--rt-priority", o.rt_priority, "real time: SCHED_FIFO priority for the services (when permitted)");
  app.add_option("--dds-rt-priority", o.dds_rt_priority,
                 "real time: SCHED_FIFO priority for every service's Cyclone DDS receive and delivery threads "
                 "(recv, recvUC, recvMC, dq.user; the recorder's stay as they are; 0: none; default: --rt-priority's)")
      ->check(CLI::Range(0, 99));
  std::vector<std::string> dds_rt_threads;
  app.add_option("--dds-rt-threads", dds_rt_threads,
                 "real time: the Cyclone DDS threads --dds-rt-priority raises in every service (default: recv, "
                 "recvUC, recvMC, dq.user)")
      ->check(CLI::IsMember({"recv", "recvUC", "recvMC", "dq.user", "dq.builtins", "tev", "gc", "lease"}))
      ->delimiter(',');
  std::string allocator_wake = "timer";
  app.add_option("--allocator-wake", allocator_wake,
                 "real time: what starts the allocator's tick: timer, or states (the fourth WheelState of the tick)")
      ->check(CLI::IsMember({"timer", "states"}))
      ->capture_default_str();
  app.add_option("--trace-every", trace_every, "recorder: keep one step in N in the trace")->capture_default_str();
  app.add_flag("--no-trace", no_trace, "recorder: write no trace");
  app.add_flag("--print", print, "print summary.json at the end");
  app.add_option("--log-level", o.log_level, "for every process")->capture_default_str();
  app.add_option("--option", o.strategy_options, "strategy option KEY=VALUE, repeatable (as ev4wd-sim --option)");
  app.add_option("--map", o.map_path, "optref map file for strategies that use one (as ev4wd-sim --map)");
  app.add_option("--d-axis", o.d_axis, "wheel FOC d-axis policy: zero or loss-min (as ev4wd-sim --d-axis)")
      ->check(CLI::IsMember({"zero", "loss-min"}))
      ->capture_default_str();
  app.add_option("--kill-wheel", kill_texts,
                 "fault injection: SIGKILL to wheel W's process at T s of the run (W@T, e.g. rl@2.0; repeatable; "
                 "separate wheel processes only). Real time: the run goes on over the wheels left; lockstep: a run "
                 "fault");
  app.add_option("--degraded-policy", degraded_policy,
                 "allocator: what a demand the wheels left cannot meet gives up first (mz-first, fx-first, "
                 "proportional; docs/faults.md)")
      ->check(CLI::IsMember({"mz-first", "fx-first", "proportional"}))
      ->capture_default_str();
  app.add_option(
         "--hang-timeout", hang_timeout_s,
         "real time: a service whose ServiceStatus heartbeat (every 50 ms) is silent this long while its process "
         "is stopped, or 5x this long in any state, is hung: the run ends with that reason (wheels: the "
         "allocator reallocates, the run goes on)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--progress-timeout", progress_timeout_s,
                 "lockstep: no step completed by any service for this long is a run FAULT naming what each service "
                 "waits for")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--attach", attach,
               "run the services that are already running (systemd units, other hosts; started without --run-id): "
               "start none and stop none, only the barrier, RUN_START, the watchdogs and RUN_STOP. Needs --domain, "
               "the services' scenario, strategy, mode and duration, and --out where their recorder writes "
               "(docs/deploy.md)");
  app.add_option("--transport", o.transport,
                 "DDS transport of the services: udp, or shm (shared memory through iceoryx: starts iox-roudi with a "
                 "memory configuration generated for the system, or uses the one running; udp with a warning if "
                 "RouDi cannot start or --secure is given; docs/dds.md, \"Transport\")")
      ->check(CLI::IsMember({"udp", "shm"}))
      ->capture_default_str();
  app.add_option("--roudi", roudi_exe, "shm: the RouDi executable to start when none runs (Debian package iceoryx)")
      ->capture_default_str();
  app.add_option("--roudi-config", roudi_config_out,
                 "write the RouDi memory configuration for shm (iox-roudi -c FILE; deploy/iceoryx/roudi.toml) to FILE "
                 "and exit");
  app.add_flag("--hold-roudi", hold_roudi,
               "start or find RouDi as for --transport shm, hold the lease until SIGINT / SIGTERM, then release it "
               "(benchmarks: ddsperf and several runs over one RouDi)");
  CLI11_PARSE(app, argc, argv);
  setup_logging("ev4wd-up", o);
  if (hold_roudi) {
    dds::ShutdownSignal signal;
    dds::RoudiOptions ro;
    ro.roudi_exe = roudi_exe;
    dds::RoudiLease lease(ro);
    if (!lease.ok()) {
      spdlog::error("--hold-roudi: {}", lease.message());
      return 1;
    }
    spdlog::info("--hold-roudi: {}; holding until SIGTERM", lease.message());
    while (!dds::ShutdownSignal::wait_for(std::chrono::milliseconds(200))) {
    }
    spdlog::info("--hold-roudi: {}", lease.release());
    return 0;
  }
  if (!roudi_config_out.empty()) {
    std::ofstream f(roudi_config_out, std::ios::trunc);
    f << dds::roudi_config_toml(dds::roudi_mempools());
    if (!f) {
      spdlog::error("--roudi-config: cannot write {}", roudi_config_out);
      return 2;
    }
    return 0;
  }
  if (!o.security_dir.empty()) {
    o.security_dir = fs::canonical(o.security_dir).string();
  }
  dds::ShutdownSignal shutdown;

  const bool domain_given = o.domain_id >= 0;
  if (domain_given) {
    try {
      check_domain_id(o.domain_id);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      return 2;
    }
  }
  if (!domain_given && attach) {
    spdlog::error("--attach needs --domain: the domain the running services are on");
    return 2;
  }
  if (!domain_given) {
    o.domain_id = 100 + static_cast<int>(getpid() % 100);
  }
  if (!o.security_dir.empty() && o.domain_id > kMaxSecuredDomainId) {
    spdlog::error(
        "--secure: domain {} is out of range 0..{} (Cyclone 0.10 reads no larger domain id in a governance "
        "document; docs/security.md)",
        o.domain_id, kMaxSecuredDomainId);
    return 2;
  }
  if (bin_dir.empty()) {
    bin_dir = fs::canonical("/proc/self/exe").parent_path().string();
  }
  if (!dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(dds_config).string()).c_str(), 1);
  } else if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    const std::string f =
        std::string(EV4WD_DEPLOY_DIR) + "/cyclonedds/" + (lockstep(o) ? "single-host-batch.xml" : "single-host.xml");
    setenv("CYCLONEDDS_URI", ("file://" + f).c_str(), 1);
  }
  o.wheel_processes = hosted ? 1 : 4;
  if (one_writer && !hosted) {
    spdlog::error("--one-writer needs --hosted-wheels");
    return 2;
  }
  o.wheel_writers = one_writer ? 1 : 4;
  std::vector<Kill> kills;
  try {
    for (const std::string& t : kill_texts) {
      kills.push_back(parse_kill(t));
      for (std::size_t i = 0; i + 1 < kills.size(); ++i) {
        if (kills[i].wheel == kills.back().wheel) {
          throw std::invalid_argument("--kill-wheel: wheel " + std::string(kWheelNames[kills.back().wheel]) +
                                      " given twice");
        }
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  if (!kills.empty() && attach) {
    spdlog::error("--kill-wheel needs processes this launcher started (not --attach)");
    return 2;
  }
  if (!kills.empty() && hosted) {
    spdlog::error("--kill-wheel needs one process per wheel (without --hosted-wheels)");
    return 2;
  }
  o.recorder = !no_recorder;
  const bool lock = lockstep(o);

  SimConfig cfg;
  try {
    cfg = make_sim_config(o);
    static_cast<void>(make_strategy(o.strategy, StrategyContext{cfg.vehicle, cfg.ts_s, cfg.map_path,
                                                                cfg.strategy_options}));  // refuse unknown names
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  const std::uint64_t steps = steps_total(cfg);
  for (const Kill& k : kills) {
    if (k.at_s >= static_cast<double>(steps) * cfg.ts_s) {
      spdlog::error("--kill-wheel {}@{}: after the end of the run ({:.3f} s)", kWheelNames[k.wheel], k.at_s,
                    static_cast<double>(steps) * cfg.ts_s);
      return 2;
    }
  }
  if (timeout_s <= 0.0) {
    timeout_s = lock ? 900.0 : cfg.maneuver.duration_s + 60.0;
  }
  fs::create_directories(out_dir + "/logs");
  fs::remove(out_dir + "/summary.json");
  const std::string logs = fs::absolute(out_dir + "/logs").string();
  // What the services write at their end and this launcher merges: never a previous run's (a killed wheel writes
  // no statistics).
  for (const auto& entry : fs::directory_iterator(logs)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind("rt-wheel-", 0) == 0 || n.rfind("rt-report-", 0) == 0 || n.rfind("allocator-", 0) == 0) {
      fs::remove(entry.path());
    }
  }

  // The domain: refuse one where another system is live (or, by default, take the next free one), and a run id
  // that every service of this run carries (ServiceStatus, RunControl): samples of another run are ignored.
  const std::uint64_t run_id = [] {
    std::random_device rd;
    const std::uint64_t id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^ static_cast<std::uint64_t>(now_ns());
    return id == 0 ? 1U : id;
  }();
  const int64_t launch_ns = now_ns();
  // The transport: shm needs a RouDi (started here with a generated memory configuration, or found running) and
  // no DDS Security; otherwise every service runs on udp, said once here (the services are told udp, so they
  // never wait for a RouDi). The lease lives until the end of main: after the services are reaped.
  const std::string transport_requested = o.transport;
  std::string transport_note;
  std::unique_ptr<dds::RoudiLease> roudi;
  if (o.transport == "shm") {
    if (!o.security_dir.empty()) {
      transport_note =
          "DDS Security is on: Cyclone DDS 0.10 carries shared-memory samples outside its encryption and access "
          "control";
    } else {
      dds::RoudiOptions ro;
      ro.roudi_exe = roudi_exe;
      roudi = std::make_unique<dds::RoudiLease>(ro);
      transport_note = roudi->message();
      if (!roudi->ok()) {
        roudi.reset();
      }
    }
    if (roudi == nullptr) {
      spdlog::warn("--transport shm: {}; falling back to udp", transport_note);
      o.transport = "udp";
    } else {
      spdlog::info("--transport shm: {}", transport_note);
    }
  }
  std::unique_ptr<Control> control;
  try {
    const dds::Clock clock = lock ? dds::Clock::kLockstep : dds::Clock::kRealtime;
    for (int attempt = 0;; ++attempt) {
      control = std::make_unique<Control>(o.domain_id, o.security_dir, clock, launch_ns);
      const DomainUse use = probe_domain(control->participant, launch_ns, std::chrono::milliseconds(1000), attach);
      if (attach ? use.launchers == 0 : !use.busy()) {  // attached: the services are ours, another launcher not
        break;
      }
      const std::string what = fmt::format(
          "domain {} is in use by another ev4wd system ({} ServiceStatus writers, {} launchers started earlier): two "
          "systems on one domain would cross-talk",
          o.domain_id, use.service_writers, use.launchers);
      if (domain_given || attempt >= 9) {
        spdlog::error("{}; refusing to start{}", what, domain_given ? " (choose another --domain)" : "");
        return 2;
      }
      control.reset();
      o.domain_id = 100 + (o.domain_id - 100 + 1) % 100;
      spdlog::warn("{}; trying domain {}", what, o.domain_id);
    }
  } catch (const std::exception& e) {
    spdlog::error("domain {}: {}", o.domain_id, e.what());
    return 1;
  }

  // The processes.
  auto common = [&](const std::string& exe, const std::string& name) {
    std::vector<std::string> a{bin_dir + "/" + exe,
                               "--domain",
                               std::to_string(o.domain_id),
                               "--mode",
                               o.mode,
                               "--scenario",
                               o.scenario,
                               "--strategy",
                               o.strategy,
                               "--wheel-processes",
                               std::to_string(o.wheel_processes),
                               "--wheel-writers",
                               std::to_string(o.wheel_writers),
                               "--recorder",
                               o.recorder ? "true" : "false",
                               "--run-id",
                               std::to_string(run_id),
                               "--log-file",
                               logs + "/" + name + ".log",
                               "--log-level",
                               o.log_level};
    if (!o.vehicle.empty()) {
      a.insert(a.end(), {"--vehicle", o.vehicle});
    }
    if (o.duration_s > 0.0) {
      a.insert(a.end(), {"--duration", fmt::format("{:.17g}", o.duration_s)});
    }
    for (const std::string& kv : o.strategy_options) {
      a.insert(a.end(), {"--option", kv});
    }
    if (!o.map_path.empty()) {
      a.insert(a.end(), {"--map", fs::absolute(o.map_path).string()});
    }
    // The recorder reads every recorded topic reliably KEEP_ALL (it must lose nothing), which Cyclone 0.10 never
    // carries over shared memory: attached to iceoryx it would gain nothing, so it is always a udp process (the
    // writers send to it over the network and to the others through shared memory in the same write).
    a.insert(a.end(), {"--d-axis", o.d_axis, "--transport", name == "recorder" ? std::string("udp") : o.transport});
    if (!o.security_dir.empty()) {
      a.insert(a.end(), {"--security", o.security_dir});
    }
    if (!lock && o.rt_priority > 0) {
      a.insert(a.end(), {"--rt-priority", std::to_string(o.rt_priority)});
    }
    if (!lock && o.dds_rt_priority >= 0 && name != "recorder") {
      a.insert(a.end(), {"--dds-rt-priority", std::to_string(o.dds_rt_priority)});
    }
    if (!lock && !dds_rt_threads.empty() && name != "recorder") {
      a.push_back("--dds-rt-threads");
      std::string list;
      for (const auto& t : dds_rt_threads) {
        list += (list.empty() ? "" : ",") + t;
      }
      a.push_back(list);
    }
    if (!lock) {
      a.insert(a.end(), {"--rt-report-file", logs + "/rt-report-" + name + ".json"});
    }
    return a;
  };
  std::vector<Child> children;
  auto add = [&](const std::string& exe, const std::string& name, std::vector<std::string> extra) {
    Child c;
    c.name = name;
    c.argv = common(exe, name);
    c.argv.insert(c.argv.end(), extra.begin(), extra.end());
    children.push_back(std::move(c));
  };
  // Real-time phases within the 1 ms period: wheels publish at 0 and the allocator answers at once; the plant
  // integrates at 500 us with the torques of the step, motion follows the new vehicle state at 600 us.
  if (!no_recorder) {
    add("ev4wd-recorder", "recorder",
        {"--out", fs::absolute(out_dir).string(), "--trace-every", std::to_string(trace_every)});
    if (no_trace) {
      children.back().argv.push_back("--no-trace");
    }
  }
  add("ev4wd-plant", "plant", lock ? std::vector<std::string>{} : std::vector<std::string>{"--phase-us", "500"});
  add("ev4wd-motion", "motion", lock ? std::vector<std::string>{} : std::vector<std::string>{"--phase-us", "600"});
  add("ev4wd-allocator", "allocator",
      {"--diagnostics-file", logs + "/allocator-diagnostics.json", "--wheel-losses-file",
       logs + "/allocator-wheels.json", "--degraded-policy", degraded_policy, "--wake", allocator_wake});
  if (hosted) {
    add("ev4wd-wheel", "wheel-flfrrlrr", {"--wheel", "fl,fr,rl,rr", "--stats-file", logs + "/rt-wheel-flfrrlrr.json"});
    if (one_writer) {
      children.back().argv.push_back("--one-writer");
    }
  } else {
    for (std::size_t w = 0; w < kWheels; ++w) {
      const std::string n(kWheelNames[w]);
      add("ev4wd-wheel", "wheel-" + n, {"--wheel", n, "--stats-file", logs + "/rt-wheel-" + n + ".json"});
      for (Kill& k : kills) {
        k.child = k.wheel == w ? children.size() - 1 : k.child;
      }
    }
  }

  if (attach) {
    children.clear();  // running already: nothing to start, nothing to stop
  }

  int rc = 0;
  const auto t_launch = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point t_run{};
  bool run_started = false;
  double run_wall_s = 0.0;
  double ready_s = 0.0;  // from the launch to every service READY (discovery; secured: with the handshakes)
  bool recorder_done = false;
  bool recorder_finished = false;  // DONE or FAULT: its summary.json is written
  int64_t epoch_ns = 0;  // t = 0 of the run: the real-time timers' common epoch; lockstep: when RUN_START was sent
  std::string lockstep_fault;
  std::string run_fault;  // why the launcher ended the run early (a service died or hung, no progress)
  nlohmann::json rejoins = nlohmann::json::array();
  nlohmann::json hangs = nlohmann::json::array();
  std::uint64_t foreign_status = 0;
  ev4wd_RunControl start{};
  start.run_id = run_id;
  try {
    for (Child& c : children) {
      if (!spawn(c, logs + "/" + c.name + ".console")) {
        throw std::runtime_error("spawn failed");
      }
      spdlog::debug("started {} (pid {})", c.name, c.pid);
    }
    spdlog::info(
        "{} processes started on domain {} ({}, transport {}), run id {:016x}, {} steps of {} with {}, mode {}",
        children.size(), o.domain_id, std::getenv("CYCLONEDDS_URI"), o.transport, run_id, steps, cfg.maneuver.name,
        o.strategy, o.mode);

    struct Seen {
      ev4wd_ServiceStatus s{};
      int64_t rx_ns = 0;  // when this launcher took it
      bool hung = false;  // real time wheels: a hang episode already reported
    };
    std::map<std::string, Seen> status;
    auto child_of = [&](const std::string& k) -> Child* {
      const std::string name = k == "plant/0"       ? "plant"
                               : k == "motion/0"    ? "motion"
                               : k == "allocator/0" ? "allocator"
                               : k == "tool/0"      ? "recorder"
                               : hosted             ? "wheel-flfrrlrr"
                                                    : "wheel-" + std::string(kWheelNames[std::stoul(k.substr(6))]);
      for (Child& c : children) {
        if (c.name == name) {
          return &c;
        }
      }
      return nullptr;
    };
    auto poll_status = [&] {
      ev4wd_ServiceStatus s{};
      while (control->status_reader.take_one(s) == 1) {
        // Attached services were started without --run-id: they say run 0 until they take this launcher's RUN_START.
        if ((s.run_id != run_id && !(attach && s.run_id == 0)) || s.role > ev4wd_ROLE_TOOL) {
          ++foreign_status;  // another run's service on this domain (run isolation): ignored, counted
          continue;
        }
        const std::string k = key(s.role, s.index);
        Seen& seen = status[k];
        if (seen.s.pid != 0 && s.pid != 0 && s.pid != seen.s.pid) {
          // A new process for this service (a restart by hand or by systemd, with the original's command line).
          const double at_s = run_started ? static_cast<double>(now_ns() - epoch_ns) * 1e-9 : 0.0;
          spdlog::warn("{}: a new process (pid {}, was {}) joined{}", k, s.pid, seen.s.pid,
                       s.joined_at_step > 0 ? fmt::format(" at step {}", s.joined_at_step) : std::string());
          rejoins.push_back({{"service", k},
                             {"pid", s.pid},
                             {"previous_pid", seen.s.pid},
                             {"joined_at_step", s.joined_at_step},
                             {"seen_at_s", at_s}});
        }
        if (s.joined_at_step > seen.s.joined_at_step) {
          for (auto& r : rejoins) {  // a new process says at which step it joined once its run loop starts
            if (r["pid"].get<std::int64_t>() == s.pid) {
              r["joined_at_step"] = s.joined_at_step;
            }
          }
        }
        seen.s = s;
        seen.rx_ns = now_ns();
      }
    };
    std::vector<std::string> expected{"plant/0", "motion/0", "allocator/0", "wheel/0",
                                      "wheel/1", "wheel/2",  "wheel/3",     "tool/0"};
    if (no_recorder) {
      expected.pop_back();
    }
    auto all_in = [&](ev4wd_ServiceState st) {
      for (const auto& k : expected) {
        auto it = status.find(k);
        if (it == status.end() || it->second.s.state < st) {
          return false;
        }
      }
      return true;
    };
    auto log_tail = [&](const std::string& name) {
      std::ifstream f(logs + "/" + name + ".log");
      std::string line;
      std::string last;
      while (std::getline(f, line)) {
        if (line.find("waiting for") != std::string::npos || line.find("[error]") != std::string::npos) {
          last = line;
        }
      }
      return last;
    };
    // 1. discovery barrier
    const auto t_disc = std::chrono::steady_clock::now();
    while (!all_in(ev4wd_SERVICE_READY)) {
      poll_status();
      const int gone = reap(children);
      if (gone >= 0) {
        const Child& c = children[static_cast<std::size_t>(gone)];
        throw std::runtime_error(c.name + " exited during start-up (" + describe(c) + "; see " + logs + "/" + c.name +
                                 ".log)");
      }
      if (dds::ShutdownSignal::requested()) {
        throw std::runtime_error("interrupted");
      }
      if (std::chrono::steady_clock::now() - t_disc > std::chrono::seconds(60)) {
        std::string missing;
        for (const auto& k : expected) {
          if (status.find(k) == status.end() || status[k].s.state < ev4wd_SERVICE_READY) {
            const Child* c = child_of(k);
            const std::string tail = c == nullptr ? "" : log_tail(c->name);
            missing += "\n  " + k + (c == nullptr ? "" : " (" + c->name + ", pid " + std::to_string(c->pid) + ")") +
                       (tail.empty() ? ": no ServiceStatus READY" : ": " + tail);
          }
        }
        throw std::runtime_error("discovery not complete after 60 s; not ready:" + missing);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ready_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_launch).count();
    spdlog::info("all services READY after {:.2f} s ({:.2f} s after the launch{})",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t_disc).count(), ready_s,
                 o.security_dir.empty() ? "" : ", secured");
    // 2. start
    start.stamp_ns = now_ns() + (lock ? 0 : 200'000'000);  // real time: the common epoch of every timer
    start.command = ev4wd_RUN_START;
    start.clock = lock ? ev4wd_LOCKSTEP_CLOCK : ev4wd_REALTIME_CLOCK;
    start.first_step = 0;
    start.last_step = steps - 1;
    start.dt_s = cfg.ts_s;
    control->run_writer.write(start);
    control->run_writer.flush();
    t_run = std::chrono::steady_clock::now();
    run_started = true;
    epoch_ns = lock ? now_ns() : start.stamp_ns;
    for (auto& [k, seen] : status) {
      seen.rx_ns = std::max(seen.rx_ns, epoch_ns);  // silence is counted from the start of the run
    }
    auto killed_key = [&](const std::string& k) {
      for (const Kill& x : kills) {
        if (x.done && k == "wheel/" + std::to_string(x.wheel)) {
          return true;
        }
      }
      return false;
    };
    auto exited_key = [&](const std::string& k) {
      const Child* c = child_of(k);
      return c != nullptr && c->exited && status[k].s.pid == c->pid;  // gone, and no new process took over
    };
    // 3. run until the recorder is done
    auto last_log = t_run;
    std::uint64_t progress = 0;
    int64_t progress_ns = now_ns();
    bool stop_sent = false;
    std::chrono::steady_clock::time_point others_done_at{};
    for (;;) {
      poll_status();
      const int64_t now_n = now_ns();
      // Every service but the recorder done: give the recorder a moment for the last samples, then tell it to
      // finish with what it has (it reports missing samples loudly).
      bool others_done = true;
      for (const auto& k : expected) {
        if (k != "tool/0" && !killed_key(k) && !exited_key(k)) {
          auto s = status.find(k);
          others_done = others_done && s != status.end() && s->second.s.state >= ev4wd_SERVICE_DONE;
        }
      }
      if (others_done && others_done_at == std::chrono::steady_clock::time_point{}) {
        others_done_at = std::chrono::steady_clock::now();
      }
      if (others_done && !stop_sent && std::chrono::steady_clock::now() - others_done_at > std::chrono::seconds(2)) {
        spdlog::warn("every service is done but the recorder: RUN_STOP");
        ev4wd_RunControl stop = start;
        stop.command = ev4wd_RUN_STOP;
        stop.stamp_ns = now_ns();
        control->run_writer.write(stop);
        control->run_writer.flush();
        stop_sent = true;
      }
      const auto it = status.find(no_recorder ? "plant/0" : "tool/0");
      if (it != status.end() &&
          (it->second.s.state == ev4wd_SERVICE_DONE || it->second.s.state == ev4wd_SERVICE_FAULT)) {
        recorder_done = it->second.s.state == ev4wd_SERVICE_DONE;
        recorder_finished = true;
        break;
      }
      // Liveness of every service: its heartbeat (ServiceStatus every 50 ms while it runs) must keep coming.
      for (const auto& k : expected) {
        Seen& seen = status[k];
        const Child* c = child_of(k);
        if (killed_key(k) || exited_key(k) || seen.s.state >= ev4wd_SERVICE_DONE) {
          continue;
        }
        const int64_t silent_ns = now_n - seen.rx_ns;
        const pid_t pid = seen.s.pid != 0 ? static_cast<pid_t>(seen.s.pid) : (c != nullptr ? c->pid : -1);
        // Lockstep: silence alone is judged after twice the progress watchdog's time, so that the watchdog, which
        // names what every service waits for, speaks first.
        const int64_t bound_ns = static_cast<int64_t>((lock ? 2.0 * progress_timeout_s : hang_timeout_s) * 1e9);
        if (silent_ns <= bound_ns) {
          seen.hung = false;
          continue;
        }
        const char st = pid > 0 ? process_state(pid) : '?';
        const bool stopped = st == 'T' || st == 't';
        if (!lock && !stopped && silent_ns <= 5 * bound_ns) {
          continue;  // running or sleeping but late: a loaded machine; 5x the bound before it counts as hung
        }
        const std::string what = fmt::format("{} (pid {}) hung: no ServiceStatus for {:.0f} ms (process state {}{})",
                                             c != nullptr ? c->name : k, pid, static_cast<double>(silent_ns) * 1e-6, st,
                                             stopped ? ": stopped" : "");
        if (!lock && k.rfind("wheel/", 0) == 0) {
          if (!seen.hung) {
            seen.hung = true;  // real time survives a wheel: the allocator leaves it out; reported once per episode
            spdlog::error("{}: the run goes on over the wheels left", what);
            hangs.push_back({{"service", k},
                             {"pid", pid},
                             {"silent_ms", static_cast<double>(silent_ns) * 1e-6},
                             {"seen_at_s", static_cast<double>(now_n - epoch_ns) * 1e-9}});
          }
          continue;
        }
        hangs.push_back({{"service", k},
                         {"pid", pid},
                         {"silent_ms", static_cast<double>(silent_ns) * 1e-6},
                         {"seen_at_s", static_cast<double>(now_n - epoch_ns) * 1e-9}});
        run_fault = what;
        throw std::runtime_error(what);
      }
      // Lockstep progress watchdog: some service must complete a step within --progress-timeout.
      if (lock) {
        std::uint64_t p = 0;
        for (const auto& [k, seen] : status) {
          p += seen.s.last_step_done;
        }
        if (p != progress) {
          progress = p;
          progress_ns = now_n;
        } else if (now_n - progress_ns > static_cast<int64_t>(progress_timeout_s * 1e9)) {
          std::string where;
          for (const auto& k : expected) {
            const Seen& seen = status[k];
            const double silent_s = static_cast<double>(now_n - seen.rx_ns) * 1e-9;
            const pid_t pid = static_cast<pid_t>(seen.s.pid);
            const std::string quiet = silent_s > 1.0 ? fmt::format(" (no ServiceStatus for {:.1f} s, pid {} state {})",
                                                                   silent_s, pid, pid > 0 ? process_state(pid) : '?')
                                                     : std::string();
            where +=
                fmt::format("; {}{} at step {}{}", k, quiet, seen.s.last_step_done,
                            seen.s.state >= ev4wd_SERVICE_DONE
                                ? " (done)"
                                : (seen.s.waiting_for != 0 ? ", waiting for " + waiting::describe(seen.s.waiting_for)
                                                           : std::string()));
          }
          run_fault = fmt::format("lockstep: no step completed for {:.1f} s (progress watchdog){}",
                                  static_cast<double>(now_n - progress_ns) * 1e-9, where);
          throw std::runtime_error(run_fault);
        }
      }
      // Fault injection: SIGKILL by PID, at t = at_s of the run.
      for (Kill& k : kills) {
        if (!k.done && now_ns() >= epoch_ns + static_cast<int64_t>(std::llround(k.at_s * 1e9))) {
          Child& c = children[k.child];
          c.injected = true;
          kill(c.pid, SIGKILL);
          k.killed_ns = now_ns();
          k.done = true;
          spdlog::warn("fault injection: SIGKILL to {} (pid {}) at t = {:.4f} s of the run", c.name, c.pid,
                       static_cast<double>(k.killed_ns - epoch_ns) * 1e-9);
          if (lock) {
            // A lockstep run cannot go on without a wheel (the launcher knows by PID; no liveliness involved).
            const std::uint64_t at = status.count("allocator/0") != 0 ? status["allocator/0"].s.last_step_done : 0;
            lockstep_fault = fmt::format(
                "lockstep: {} was killed (--kill-wheel {}@{}) with the allocator at step {}: a lockstep run needs "
                "every wheel and cannot go on (run FAULT). Reallocation over the wheels left is real time only "
                "(--mode realtime)",
                c.name, kWheelNames[k.wheel], k.at_s, at);
            run_fault = lockstep_fault;
            throw std::runtime_error(lockstep_fault);
          }
        }
      }
      const int gone = reap(children);
      if (gone >= 0 && !lock && !hosted && children[static_cast<std::size_t>(gone)].name.rfind("wheel-", 0) == 0) {
        // Real time survives a wheel: the allocator reallocates over the wheels left, the plant and the recorder
        // go on without it. Not an experiment: the launcher still exits 1, with the run recorded.
        Child& c = children[static_cast<std::size_t>(gone)];
        c.tolerated = true;
        c.exited_ns = now_ns();
        spdlog::error("{} exited during the run ({}; see {}/{}.log): the run goes on over the wheels left", c.name,
                      describe(c), logs, c.name);
      } else if (gone >= 0) {
        const Child& c = children[static_cast<std::size_t>(gone)];
        run_fault =
            c.name + " exited during the run (" + describe(c) + "; see " + logs + "/" + c.name + ".log)" +
            (lock && c.name.rfind("wheel-", 0) == 0
                 ? ": a lockstep run needs every wheel (run FAULT; only real time reallocates over the wheels left)"
                 : "");
        throw std::runtime_error(run_fault);
      }
      if (dds::ShutdownSignal::requested()) {
        run_fault = "interrupted";
        throw std::runtime_error(run_fault);
      }
      const auto now = std::chrono::steady_clock::now();
      if (now - t_run > std::chrono::duration<double>(timeout_s)) {
        run_fault = fmt::format("run not finished after {:.0f} s (--timeout)", timeout_s);
        throw std::runtime_error(run_fault);
      }
      if (now - last_log > std::chrono::seconds(10)) {
        last_log = now;
        spdlog::info("recorder at step {} of {}", it == status.end() ? 0 : it->second.s.last_step_done, steps);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    for (const auto& [k, seen] : status) {
      if (seen.s.state == ev4wd_SERVICE_FAULT) {
        spdlog::error("{} reported FAULT (code {}) at step {}", k, seen.s.fault_code, seen.s.last_step_done);
        rc = 1;
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    rc = 1;
  }
  if (run_started) {
    run_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_run).count();
  }
  // RUN_STOP to everyone; a recorder still recording writes its summary of what it has (bounded wait).
  if (control) {
    try {
      start.command = ev4wd_RUN_STOP;
      start.stamp_ns = now_ns();
      control->run_writer.write(start);
      control->run_writer.flush();
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
      while (run_started && !recorder_finished && !no_recorder && std::chrono::steady_clock::now() < until) {
        ev4wd_ServiceStatus s{};
        while (control->status_reader.take_one(s) == 1) {
          if (s.run_id == run_id && s.role == ev4wd_ROLE_TOOL &&
              (s.state == ev4wd_SERVICE_DONE || s.state == ev4wd_SERVICE_FAULT)) {
            recorder_finished = true;
          }
        }
        const Child* rec = children.empty() ? nullptr : &children.front();
        if (rec != nullptr && rec->name == "recorder" && rec->exited) {
          break;
        }
        reap(children);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    } catch (const std::exception& e) {
      spdlog::error("RUN_STOP: {}", e.what());
    }
  }
  // 4. stop everyone by PID and reap
  stop_all(children, stop_grace_s);
  for (const Child& c : children) {
    if (c.injected && c.exited && !c.killed && WIFSIGNALED(c.status) && WTERMSIG(c.status) == SIGKILL) {
      spdlog::info("{} (pid {}): {}", c.name, c.pid, describe(c));
    } else if (!child_ok(c)) {
      spdlog::error("{} (pid {}): {}; log {}/{}.log", c.name, c.pid, describe(c), logs, c.name);
      rc = 1;
    }
  }
  const bool any_killed = std::any_of(kills.begin(), kills.end(), [](const Kill& k) { return k.done; });
  if (!recorder_done) {
    rc = 1;
  }
  const double total_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_launch).count();
  const std::string summary_path = out_dir + "/summary.json";
  if (!fs::exists(summary_path) && !no_recorder) {
    // The recorder died (or never finished): a summary of what the launcher knows, so that the record never
    // claims more than it holds (docs/summary-json.md, "no record").
    const Child* rec = nullptr;
    for (const Child& c : children) {
      rec = c.name == "recorder" ? &c : rec;
    }
    nlohmann::json j;
    j["scenario"] = cfg.maneuver.name;
    j["strategy"] = o.strategy;
    j["mode"] = lock ? "distributed-lockstep" : "distributed-realtime";
    j["steps"] = nullptr;
    j["energy_kj"] = nullptr;
    j["recorder"] = {{"complete", false},
                     {"steps_expected", steps},
                     {"exit", rec == nullptr ? std::string("not started") : describe(*rec)}};
    j["warning"] = fmt::format("NO RECORD: the recorder wrote no summary ({}); every figure is missing",
                               rec == nullptr ? std::string("not started") : describe(*rec));
    spdlog::error("{}: writing the launcher's summary", j["warning"].get<std::string>());
    write_json_file(summary_path, j);
    rc = 1;
  }
  if (fs::exists(summary_path)) {
    try {
      nlohmann::json j;
      {
        std::ifstream f(summary_path);
        f >> j;
      }
      j["strategy_diagnostics"] = nlohmann::json::object();
      if (fs::exists(logs + "/allocator-diagnostics.json")) {
        std::ifstream df(logs + "/allocator-diagnostics.json");
        df >> j["strategy_diagnostics"];
      }
      j["launcher"] = {{"processes", children.size()},
                       {"attached", attach},
                       {"hosted_wheels", hosted},
                       {"one_writer", one_writer},
                       {"domain", o.domain_id},
                       {"run_wall_s", run_wall_s},
                       {"total_wall_s", total_wall_s},
                       {"all_exited_cleanly", rc == 0 && !any_killed},
                       {"run_id", fmt::format("{:016x}", run_id)},
                       {"run_fault", run_fault.empty() ? nlohmann::json(nullptr) : nlohmann::json(run_fault)},
                       {"rejoins", rejoins},
                       {"hangs", hangs},
                       {"foreign_status_samples", foreign_status},
                       {"ready_s", ready_s}};
      j["security"] = security_json(o.security_dir);
      j["transport"] = {{"requested", transport_requested},
                        {"used", o.transport},
                        {"roudi", transport_note.empty() ? nlohmann::json(nullptr) : nlohmann::json(transport_note)}};
      nlohmann::json losses;
      if (fs::exists(logs + "/allocator-wheels.json")) {
        std::ifstream lf(logs + "/allocator-wheels.json");
        lf >> losses;
      }
      nlohmann::json exits = nlohmann::json::array();
      for (const Child& c : children) {
        if (c.tolerated) {
          const double at_s = static_cast<double>(c.exited_ns - epoch_ns) * 1e-9;
          exits.push_back({{"process", c.name},
                           {"pid", c.pid},
                           {"exit", describe(c)},
                           {"seen_at_s", at_s},
                           {"seen_at_step", static_cast<std::uint64_t>(std::max(0.0, std::floor(at_s / cfg.ts_s)))}});
        }
      }
      j["launcher"]["wheel_exits"] = exits;
      if (!kills.empty()) {
        j["fault_injection"] =
            fault_injection_json(kills, children, losses, j, epoch_ns, cfg.ts_s, lock, rc == 0, lockstep_fault);
      }
      if (!lock) {
        nlohmann::json rt;
        for (const auto& entry : fs::directory_iterator(logs)) {
          const std::string n = entry.path().filename().string();
          if (n.rfind("rt-wheel-", 0) == 0) {
            std::ifstream f(entry.path());
            nlohmann::json w;
            f >> w;
            for (auto& [wk, wv] : w.items()) {
              rt["wheels"][wk] = wv;
            }
          }
        }
        double p50 = 0, p99 = 0, mx = 0;
        std::uint64_t misses = 0, n_steps = 0;
        for (auto& [wk, wv] : rt["wheels"].items()) {
          p50 = std::max(p50, wv["latency_us"]["p50"].get<double>());
          p99 = std::max(p99, wv["latency_us"]["p99"].get<double>());
          mx = std::max(mx, wv["latency_us"]["max"].get<double>());
          misses += wv["deadline_misses"].get<std::uint64_t>();
          n_steps += wv["steps"].get<std::uint64_t>();
        }
        if (n_steps > 0) {
          rt["worst_wheel_latency_us"] = {{"p50", p50}, {"p99", p99}, {"max", mx}};
          rt["deadline_misses"] = misses;
          rt["deadline_miss_rate"] = static_cast<double>(misses) / static_cast<double>(n_steps);
        } else {
          // No wheel wrote statistics for this launcher (--attach: the wheels were not started with its
          // --stats-file; their logs have the figures): unknown, not zero.
          rt["worst_wheel_latency_us"] = {{"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
          rt["deadline_misses"] = nullptr;
          rt["deadline_miss_rate"] = nullptr;
        }
        if (!losses.is_null()) {
          rt["allocator_wheels"] = losses;
        }
        // Every service's real-time report (scheduling asked and granted, page faults and context switches of the
        // loop, its part of the loop budget): merged, one histogram per hop over every process that measures it.
        std::vector<nlohmann::json> reports;
        for (const auto& entry : fs::directory_iterator(logs)) {
          if (entry.path().filename().string().rfind("rt-report-", 0) == 0) {
            std::ifstream f(entry.path());
            reports.push_back(nlohmann::json::parse(f));
          }
        }
        std::sort(reports.begin(), reports.end(),
                  [](const nlohmann::json& a, const nlohmann::json& b) { return a["service"] < b["service"]; });
        const nlohmann::json merged = ::ev4wd::rt::merge_realtime_reports(reports);
        rt["scheduling"] = merged["scheduling"];
        rt["resources"] = merged["resources"];
        rt["loop_budget"] = merged["loop_budget"];
        rt["own_stalls"] = merged["own_stalls"];
        j["realtime"] = rt;
        name_stalls_where_the_balance_broke(j);
        if (n_steps > 0) {
          spdlog::info(
              "real time: loop latency (worst wheel) p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us; deadline "
              "misses {} ({:.3f} %)",
              p50, p99, mx, misses, 100.0 * j["realtime"]["deadline_miss_rate"].get<double>());
        } else {
          spdlog::warn("real time: no wheel statistics (latency, deadline misses: see the wheels' logs)");
        }
      }
      write_json_file(summary_path, j);
      if (j["energy_kj"].is_number() && j.contains("tracking_sse")) {
        spdlog::info(
            "energy {:.6f} kJ, tracking sse vx {:.9g}, yaw rate {:.9g}; run {:.2f} s wall ({} steps), total "
            "{:.2f} s",
            j["energy_kj"].get<double>(), j["tracking_sse"]["vx"].get<double>(),
            j["tracking_sse"]["yaw_rate"].get<double>(), run_wall_s, j["steps"].get<std::uint64_t>(), total_wall_s);
      }
      spdlog::info("wrote {}", summary_path);
      if (print) {
        std::cout << j.dump(2) << '\n';
      }
    } catch (const std::exception& e) {
      spdlog::error("{}: {}", summary_path, e.what());
      rc = 1;
    }
  } else if (no_recorder) {
    spdlog::info("run {:.2f} s wall ({} steps, no recorder), total {:.2f} s", run_wall_s, steps, total_wall_s);
  } else {
    spdlog::error("no summary.json was written");
    rc = 1;
  }
  spdlog::info("{}", rc != 0      ? "FAILED"
                     : any_killed ? "all processes exited cleanly but the wheels killed by fault injection"
                                  : "all processes exited cleanly");
  if (roudi != nullptr) {
    control.reset();
    spdlog::info("{}", roudi->release());
  }
  return rc;
}

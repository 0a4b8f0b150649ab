#include "run.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "alloc/strategy.hpp"
#include "control/wheel_fault.hpp"
#include "runtime/shell.hpp"
#include "sim/summary.hpp"

extern char** environ;

namespace ev4wd::chaos {
namespace {

namespace fs = std::filesystem;
using svc::now_ns;

int64_t wall_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string iso_time(int64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:06d}Z", buf, static_cast<int>((ns % 1'000'000'000) / 1000));
}

std::vector<std::string> read_nul_list(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> out;
  for (std::string a; std::getline(f, a, '\0');) {
    out.push_back(a);
  }
  return out;
}

/// /proc/PID/stat state letter ('?' if gone).
char proc_state(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(f, line);
  const std::size_t p = line.rfind(')');
  return p == std::string::npos || p + 2 >= line.size() ? '?' : line[p + 2];
}

bool exists(pid_t pid) {
  const char st = proc_state(pid);
  return st != '?' && st != 'Z' && st != 'X';
}

long rss_kb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("VmRSS:", 0) == 0) {
      return std::strtol(line.c_str() + 6, nullptr, 10);
    }
  }
  return -1;
}

/// The 1-minute load average (/proc/loadavg): what else the machine was doing.
double load_average() {
  std::ifstream f("/proc/loadavg");
  double v = -1.0;
  f >> v;
  return v;
}

long fd_count(pid_t pid) {
  DIR* d = opendir(("/proc/" + std::to_string(pid) + "/fd").c_str());
  if (d == nullptr) {
    return -1;
  }
  long n = 0;
  while (const dirent* e = readdir(d)) {
    n += e->d_name[0] != '.' ? 1 : 0;
  }
  closedir(d);
  return n;
}

std::string role_key(ev4wd_ServiceRole role, std::uint16_t index) {
  static const char* names[] = {"plant", "motion", "allocator", "wheel", "tool"};
  return std::string(role <= ev4wd_ROLE_TOOL ? names[role] : "?") + "/" + std::to_string(index);
}

std::string target_of_key(const std::string& k) {
  if (k.rfind("wheel/", 0) == 0) {
    return "wheel-" + std::string(kWheelNames[std::stoul(k.substr(6)) % kWheels]);
  }
  return k == "tool/0" ? "recorder" : k.substr(0, k.find('/'));
}

pid_t spawn_in_group(const std::vector<std::string>& argv, const std::vector<std::string>& env, pid_t pgid,
                     const std::string& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  if (pgid >= 0) {
    posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&at, pgid);
  }
  std::vector<std::string> a = argv;
  std::vector<std::string> e = env;
  std::vector<char*> args;
  for (auto& x : a) {
    args.push_back(x.data());
  }
  args.push_back(nullptr);
  std::vector<char*> envp;
  for (auto& x : e) {
    envp.push_back(x.data());
  }
  envp.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &fa, &at, args.data(), e.empty() ? environ : envp.data());
  posix_spawnattr_destroy(&at);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

std::string describe_status(int st) {
  if (WIFEXITED(st)) {
    return "exit " + std::to_string(WEXITSTATUS(st));
  }
  if (WIFSIGNALED(st)) {
    return std::string("signal ") + sigabbrev_np(WTERMSIG(st));
  }
  return "?";
}

/// The fault log: one JSON object per line, flushed at once (a crash of this tool keeps what was logged).
class FaultLog {
 public:
  explicit FaultLog(const std::string& path) : f_(path, std::ios::trunc) {
    if (!f_) {
      throw std::runtime_error(path + ": cannot write the fault log");
    }
  }
  /// Adds the clocks: wall time (UTC), CLOCK_MONOTONIC (the services' stamps), run time and step of the run.
  void write(nlohmann::json e, int64_t mono, int64_t epoch_ns, double dt_s) {
    e["seq"] = seq_++;
    e["wall_time"] = iso_time(wall_ns() - (now_ns() - mono));
    e["mono_ns"] = mono;
    if (epoch_ns > 0) {
      const double run_s = static_cast<double>(mono - epoch_ns) * 1e-9;
      e["run_s"] = run_s;
      if (!e.contains("step")) {
        e["step"] = run_s >= 0.0 ? static_cast<std::int64_t>(std::floor(run_s / dt_s)) : -1;
      }
    }
    f_ << e.dump() << '\n';
    f_.flush();
  }

 private:
  std::ofstream f_;
  std::uint64_t seq_ = 0;
};

struct Proc {
  pid_t pid = -1;
  std::string service;   // "wheel/2"
  bool spawned = false;  // started by this tool (a restart): this tool reaps it
  bool reaped = false;
  int status = 0;
  bool signalled = false;  // this tool sent it SIGKILL / SIGTERM
  bool gone = false;       // seen to disappear
  int64_t gone_ns = 0;
  long rss_first = -1, rss_last = -1, rss_max = -1, fd_first = -1, fd_last = -1, fd_max = -1;
  // growth is counted from a sample once the process has run 2 s and the run 5 s (start-up and first touches of
  // preallocated buffers are not growth)
  long rss_base = -1, fd_base = -1;
  int64_t base_ns = 0;
  int64_t first_ns = 0, last_ns = 0;
  std::uint64_t samples = 0;
};

/// A delayed action: SIGCONT after a stop, a new process after a restart, the end of a self-reported fault.
struct Pending {
  int64_t at_ns = 0;
  std::size_t fault = 0;
  enum class What { kCont, kSpawn, kClear } what = What::kCont;
  pid_t pid = -1;
  std::vector<std::string> argv, env;
  std::string cwd;
  bool done = false;
};

Pending make_pending(int64_t at_ns, std::size_t fault, Pending::What what, pid_t pid) {
  Pending p;
  p.at_ns = at_ns;
  p.fault = fault;
  p.what = what;
  p.pid = pid;
  return p;
}

}  // namespace

int run_campaign(const Campaign& campaign, const RunOptions& ro) {
  dds::ShutdownSignal shutdown;
  fs::create_directories(ro.out_dir);
  const std::string out = fs::absolute(ro.out_dir).string();
  const std::string run_dir = out + "/run";
  int domain = ro.domain >= 0 ? ro.domain : 100 + static_cast<int>(getpid() % 100);
  svc::check_domain_id(domain);
  FaultLog log(out + "/faults.jsonl");
  std::ofstream resources(out + "/resources.csv", std::ios::trunc);
  resources << "t_s,pid,service,rss_kb,fds\n";

  // The same Cyclone configuration as the system's (the launcher's default in real time), so that this tool's
  // participant finds it.
  if (!ro.dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(ro.dds_config).string()).c_str(), 1);
  } else if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_DEPLOY_DIR) + "/cyclonedds/single-host.xml").c_str(), 1);
  }
  // 1. The system.
  pid_t launcher = -1;
  std::vector<std::string> largv;
  if (!ro.attach) {
    const std::string bin = ro.bin_dir.empty() ? fs::canonical("/proc/self/exe").parent_path().string() : ro.bin_dir;
    largv = {bin + "/ev4wd-launch",
             "--bin-dir",
             bin,
             "--mode",
             "realtime",
             "--scenario",
             campaign.system.scenario,
             "--strategy",
             campaign.system.strategy,
             "--out",
             run_dir,
             "--domain",
             std::to_string(domain),
             "--trace-every",
             "1"};
    if (campaign.system.duration_s > 0.0) {
      largv.insert(largv.end(), {"--duration", fmt::format("{:.17g}", campaign.system.duration_s)});
    }
    if (!ro.dds_config.empty()) {
      largv.insert(largv.end(), {"--dds-config", ro.dds_config});
    }
    largv.insert(largv.end(), campaign.system.args.begin(), campaign.system.args.end());
    largv.insert(largv.end(), ro.launcher_args.begin(), ro.launcher_args.end());
    fs::create_directories(run_dir);
    launcher = spawn_in_group(largv, {}, -1, out + "/launcher.log");  // in this tool's process group
    if (launcher <= 0) {
      spdlog::error("cannot start {}", largv[0]);
      return 1;
    }
    spdlog::info("started the system: {} (pid {}, domain {})", largv[0], launcher, domain);
  }
  // Restarted services join this tool's process group, like the launcher and its services: whoever started this
  // tool can end everything with one kill of the group.
  const pid_t pgid = getpgrp();

  // 2. Watching it.
  const dds::Participant participant = dds::make_participant(domain, "", "chaos");
  const dds::Clock clock = dds::Clock::kRealtime;
  const dds::Topic<ev4wd_RunControl> run_topic(participant, clock);
  const dds::Topic<ev4wd_ServiceStatus> status_topic(participant, clock);
  const dds::Topic<ev4wd_AllocatorStatus> as_topic(participant, clock);
  const dds::Topic<ev4wd_WheelState> ws_topic(participant, clock);
  dds::Reader<ev4wd_RunControl> run_reader(participant, run_topic);
  dds::QosSpec deep = status_topic.spec();
  deep.history_depth = 64;
  dds::Reader<ev4wd_ServiceStatus> status_reader(participant, status_topic, deep);
  dds::QosSpec every = as_topic.spec();
  every.history_depth = 2000;  // every sample between two polls (1 kHz, polled every ms; bounded memory)
  every.deadline_ns = DDS_INFINITY;
  dds::Reader<ev4wd_AllocatorStatus> as_reader(participant, as_topic, every);
  dds::QosSpec every_ws = ws_topic.spec();
  every_ws.history_depth = 500;
  every_ws.deadline_ns = DDS_INFINITY;
  dds::Reader<ev4wd_WheelState> ws_reader(participant, ws_topic, every_ws);

  const std::vector<Fault> faults = expand(campaign, 1e-3);
  nlohmann::json cj = {{"name", campaign.name},
                       {"source", campaign.source},
                       {"system",
                        {{"scenario", campaign.system.scenario},
                         {"strategy", campaign.system.strategy},
                         {"duration_s", campaign.system.duration_s},
                         {"args", campaign.system.args}}},
                       {"domain", domain},
                       {"attach", ro.attach},
                       {"launcher_argv", largv},
                       {"faults", nlohmann::json::array()}};
  if (campaign.random) {
    cj["random_seed"] = campaign.random->seed;
  }
  for (std::size_t i = 0; i < faults.size(); ++i) {
    nlohmann::json f = to_json(faults[i]);
    f["index"] = i;
    cj["faults"].push_back(f);
  }
  write_json_file(out + "/campaign.json", cj);

  std::uint64_t run_id = 0;
  int64_t epoch = 0;
  double dt = 1e-3;
  std::uint64_t last_step = 0;
  bool stop_seen = false;
  std::map<std::string, ev4wd_ServiceStatus> status;
  std::map<pid_t, Proc> procs;
  std::vector<Pending> pending;
  std::size_t next_fault = 0;
  std::uint32_t prev_mask = 0xFU;
  bool have_as = false;
  ev4wd_AllocatorStatus last_as{};
  PerWheel<std::uint32_t> prev_health{};
  PerWheel<bool> stale{};
  PerWheel<bool> zero_logged{};
  bool recorder_done = false;
  int launcher_rc = -1;
  std::string launcher_exit = "not started here (attach)";
  std::uint64_t allocator_samples = 0;
  int64_t next_resources = 0;
  const int64_t t_begin = now_ns();
  const double load_start = load_average();
  std::uint64_t injected = 0;
  std::uint64_t failed = 0;

  auto event = [&](nlohmann::json e, int64_t mono) { log.write(std::move(e), mono, epoch, dt); };
  auto track = [&](pid_t pid, const std::string& service, bool spawned) {
    if (pid <= 0) {
      return;
    }
    auto [it, fresh] = procs.try_emplace(pid);
    if (fresh) {
      it->second.pid = pid;
      it->second.service = service;
      it->second.spawned = spawned;
    }
  };
  // A system this tool started is in its process group: ServiceStatus from any other process (another system on the
  // domain: a launcher that found it busy refuses to start, and the domain's other system speaks on), and a RUN_START
  // of another run, are ignored, and no signal ever goes to a process outside the group.
  std::uint64_t own_run_id = 0;  // not attached: the run id our services carry (the launcher passes --run-id)
  std::uint64_t foreign_status = 0;
  auto in_group = [&](pid_t pid) { return ro.attach || (pid > 0 && getpgid(pid) == pgid); };
  auto pid_of = [&](const std::string& key) -> pid_t {
    auto it = status.find(key);
    return it == status.end() ? -1 : static_cast<pid_t>(it->second.pid);
  };

  auto inject = [&](std::size_t i, int64_t now) {
    const Fault& f = faults[i];
    const std::string key = service_key(f.target);
    const pid_t pid = pid_of(key);
    nlohmann::json e = {{"event", "inject"},  {"index", i},     {"fault", fault_kind_name(f.kind)},
                        {"target", f.target}, {"service", key}, {"pid", pid},
                        {"at_s", f.at_s}};
    if (pid <= 0 || !exists(pid) || !in_group(pid)) {
      e["event"] = "inject_failed";
      e["reason"] = pid <= 0       ? "no process known for the service (no ServiceStatus)"
                    : !exists(pid) ? "process not running"
                                   : "process not in this tool's process group (another system)";
      ++failed;
      spdlog::error("fault {} ({} {}): {}", i, fault_kind_name(f.kind), f.target, e["reason"].get<std::string>());
      event(e, now);
      return;
    }
    int rc = 0;
    switch (f.kind) {
      case FaultKind::kKill:
        rc = kill(pid, SIGKILL);
        e["signal"] = "SIGKILL";
        procs[pid].signalled = true;
        break;
      case FaultKind::kTerm:
        rc = kill(pid, SIGTERM);
        e["signal"] = "SIGTERM";
        procs[pid].signalled = true;
        break;
      case FaultKind::kStop:
        rc = kill(pid, SIGSTOP);
        e["signal"] = "SIGSTOP";
        e["duration_s"] = f.duration_s;
        pending.push_back(make_pending(now + static_cast<int64_t>(f.duration_s * 1e9), i, Pending::What::kCont, pid));
        break;
      case FaultKind::kRestart: {
        const std::string proc = "/proc/" + std::to_string(pid);
        Pending p = make_pending(now + static_cast<int64_t>(f.duration_s * 1e9), i, Pending::What::kSpawn, pid);
        p.argv = read_nul_list(proc + "/cmdline");
        p.env = read_nul_list(proc + "/environ");
        std::error_code ec;
        p.cwd = fs::read_symlink(proc + "/cwd", ec).string();
        rc = kill(pid, SIGKILL);
        e["signal"] = "SIGKILL";
        e["restart_delay_s"] = f.duration_s;
        procs[pid].signalled = true;
        if (p.argv.empty()) {
          e["restart_failed"] = "cannot read the command line";
        } else {
          pending.push_back(std::move(p));
        }
        break;
      }
      case FaultKind::kTorqueLost:
      case FaultKind::kTorqueStuck:
      case FaultKind::kDerate: {
        WheelFault wf;
        wf.kind = f.kind == FaultKind::kTorqueLost    ? WheelFaultKind::kTorqueLost
                  : f.kind == FaultKind::kTorqueStuck ? WheelFaultKind::kTorqueStuck
                                                      : WheelFaultKind::kDerated;
        wf.fraction = f.fraction;
        wf.wheel_mask = 1U << wheel_index(f.target);
        sigval v{};
        v.sival_int = encode_wheel_fault(wf);
        rc = sigqueue(pid, wheel_fault_signal(), v);
        e["signal"] = fmt::format("SIGRTMIN+3 value {}", v.sival_int);
        e["duration_s"] = f.duration_s;
        if (f.kind == FaultKind::kDerate) {
          e["fraction"] = f.fraction;
        }
        if (f.duration_s > 0.0) {
          pending.push_back(
              make_pending(now + static_cast<int64_t>(f.duration_s * 1e9), i, Pending::What::kClear, pid));
        }
        break;
      }
    }
    if (rc != 0) {
      e["event"] = "inject_failed";
      e["reason"] = std::strerror(errno);
      ++failed;
    } else {
      ++injected;
    }
    spdlog::info("fault {}: {} {} (pid {}) at {:.3f} s", i, fault_kind_name(f.kind), f.target, pid,
                 epoch > 0 ? static_cast<double>(now - epoch) * 1e-9 : 0.0);
    event(e, now);
  };

  auto run_pending = [&](int64_t now) {
    for (Pending& p : pending) {
      if (p.done || now < p.at_ns) {
        continue;
      }
      p.done = true;
      const Fault& f = faults[p.fault];
      nlohmann::json e = {{"index", p.fault},
                          {"fault", fault_kind_name(f.kind)},
                          {"target", f.target},
                          {"service", service_key(f.target)}};
      if (p.what == Pending::What::kCont) {
        kill(p.pid, SIGCONT);
        e["event"] = "resume";
        e["pid"] = p.pid;
        e["signal"] = "SIGCONT";
      } else if (p.what == Pending::What::kClear) {
        WheelFault wf;
        wf.kind = WheelFaultKind::kNone;
        wf.wheel_mask = 1U << wheel_index(f.target);
        sigval v{};
        v.sival_int = encode_wheel_fault(wf);
        const pid_t pid = pid_of(service_key(f.target));
        sigqueue(pid > 0 ? pid : p.pid, wheel_fault_signal(), v);
        e["event"] = "clear";
        e["pid"] = pid > 0 ? pid : p.pid;
      } else {
        std::error_code ec;
        const fs::path cwd = fs::current_path();
        if (!p.cwd.empty()) {
          fs::current_path(p.cwd, ec);
        }
        const std::string console = fmt::format("{}/restarted-{}.console", out, f.target);
        const pid_t fresh = spawn_in_group(p.argv, p.env, pgid, console);
        fs::current_path(cwd, ec);
        e["event"] = "restart";
        e["pid"] = fresh;
        e["previous_pid"] = p.pid;
        if (fresh > 0) {
          track(fresh, service_key(f.target), true);
        } else {
          e["event"] = "restart_failed";
          ++failed;
        }
      }
      event(e, now);
    }
  };

  auto sample_resources = [&](int64_t now) {
    for (auto& [pid, p] : procs) {
      if (p.gone) {
        continue;
      }
      if (!exists(pid)) {
        p.gone = true;
        p.gone_ns = now;
        const bool ours = p.signalled;
        const bool ended = stop_seen || recorder_done;
        nlohmann::json e = {{"event", ours ? "exit" : (ended ? "exit_at_end" : "vanished")},
                            {"pid", pid},
                            {"service", p.service},
                            {"target", target_of_key(p.service)}};
        if (!ours && !ended) {
          spdlog::warn("{} (pid {}) disappeared without a fault sent to it", p.service, pid);
        }
        event(e, now);
        continue;
      }
      const long rss = rss_kb(pid);
      const long fds = fd_count(pid);
      if (rss < 0) {
        continue;
      }
      if (p.samples == 0) {
        p.rss_first = rss;
        p.fd_first = fds;
        p.first_ns = now;
      }
      if (p.rss_base < 0 && epoch > 0 && now - p.first_ns >= 2'000'000'000 && now - epoch >= 5'000'000'000) {
        p.rss_base = rss;
        p.fd_base = fds;
        p.base_ns = now;
      }
      p.rss_last = rss;
      p.fd_last = fds;
      p.last_ns = now;
      p.rss_max = std::max(p.rss_max, rss);
      p.fd_max = std::max(p.fd_max, fds);
      ++p.samples;
      resources << fmt::format("{:.3f},{},{},{},{}\n", epoch > 0 ? static_cast<double>(now - epoch) * 1e-9 : 0.0, pid,
                               p.service, rss, fds);
    }
  };

  auto reap_children = [&](int64_t now) {
    for (auto& [pid, p] : procs) {
      if (p.spawned && !p.reaped) {
        int st = 0;
        if (waitpid(pid, &st, WNOHANG) == pid) {
          p.reaped = true;
          p.status = st;
          event({{"event", "reaped"},
                 {"pid", pid},
                 {"service", p.service},
                 {"target", target_of_key(p.service)},
                 {"exit", describe_status(st)}},
                now);
        }
      }
    }
    if (launcher > 0 && launcher_rc < 0) {
      int st = 0;
      if (waitpid(launcher, &st, WNOHANG) == launcher) {
        launcher_rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
        launcher_exit = describe_status(st);
        event({{"event", "launcher_exit"}, {"pid", launcher}, {"exit", launcher_exit}}, now);
      }
    }
  };

  // 3. The loop: every millisecond, until the launcher is gone (or, attached, the recorder is done).
  int64_t end_seen_ns = 0;
  for (;;) {
    const int64_t now = now_ns();
    ev4wd_RunControl rc{};
    while (run_reader.take_one(rc) == 1) {
      if (!ro.attach && (own_run_id == 0 || rc.run_id != own_run_id)) {
        continue;  // another system's run (or ours before any of our services spoke: they speak long before it)
      }
      if (rc.command == ev4wd_RUN_START && rc.run_id != run_id) {
        run_id = rc.run_id;
        epoch = rc.stamp_ns;
        dt = rc.dt_s > 0.0 ? rc.dt_s : 1e-3;
        last_step = rc.last_step;
        if (rc.clock != ev4wd_REALTIME_CLOCK) {
          spdlog::error("the run is lockstep: ev4wd-chaos needs a real-time run (--mode realtime)");
        }
        event({{"event", "run_start"},
               {"run_id", fmt::format("{:016x}", run_id)},
               {"epoch_mono_ns", epoch},
               {"dt_s", dt},
               {"last_step", last_step},
               {"step", 0}},
              epoch);
      } else if (rc.command == ev4wd_RUN_STOP && rc.run_id == run_id && !stop_seen && run_id != 0) {
        stop_seen = true;
        event({{"event", "run_stop"}}, now);
      }
    }
    ev4wd_ServiceStatus s{};
    while (status_reader.take_one(s) == 1) {
      if (!in_group(static_cast<pid_t>(s.pid))) {
        ++foreign_status;
        continue;
      }
      if (!ro.attach && own_run_id == 0) {
        own_run_id = s.run_id;
      }
      if (run_id != 0 && s.run_id != run_id) {
        continue;
      }
      const std::string key = role_key(s.role, s.index);
      auto it = status.find(key);
      if (it != status.end() && it->second.pid != s.pid && s.pid != 0) {
        event({{"event", "new_process"},
               {"service", key},
               {"target", target_of_key(key)},
               {"pid", s.pid},
               {"previous_pid", it->second.pid},
               {"joined_at_step", s.joined_at_step}},
              now);
      }
      if (it != status.end() && s.state != it->second.state &&
          (s.state == ev4wd_SERVICE_FAULT || s.state == ev4wd_SERVICE_DONE)) {
        event({{"event", s.state == ev4wd_SERVICE_FAULT ? "service_fault" : "service_done"},
               {"service", key},
               {"pid", s.pid},
               {"fault_code", s.fault_code},
               {"last_step_done", s.last_step_done}},
              now);
      }
      status[key] = s;
      track(static_cast<pid_t>(s.pid), key, false);
      if (key == "tool/0" && (s.state == ev4wd_SERVICE_DONE || s.state == ev4wd_SERVICE_FAULT) && run_id != 0) {
        recorder_done = true;
      }
    }
    ev4wd_AllocatorStatus a{};
    while (as_reader.take_one(a) == 1) {
      ++allocator_samples;
      const std::uint32_t mask = a.wheels_alive_mask & 0xFU;
      if (!have_as) {
        prev_mask = 0xFU;
      }
      for (std::size_t w = 0; w < kWheels; ++w) {
        const std::uint32_t bit = 1U << w;
        if ((prev_mask & bit) != (mask & bit)) {
          event({{"event", (mask & bit) != 0 ? "readmitted" : "excluded"},
                 {"target", "wheel-" + std::string(kWheelNames[w])},
                 {"service", "wheel/" + std::to_string(w)},
                 {"step", a.step},
                 {"sample_stamp_ns", a.stamp_ns},
                 {"wheels_allocated", mask}},
                a.stamp_ns);
        }
      }
      prev_mask = mask;
      have_as = true;
      last_as = a;
    }
    ev4wd_WheelState ws{};
    while (ws_reader.take_one(ws) == 1) {
      if (ws.wheel >= kWheels) {
        continue;
      }
      const std::size_t w = ws.wheel;
      // A wheel's event: its name, service, torque, step and stamp, and what the event adds.
      const auto wheel_event = [&](const char* name, const nlohmann::json& extra) {
        nlohmann::json e{{"event", name},
                         {"target", "wheel-" + std::string(kWheelNames[w])},
                         {"service", "wheel/" + std::to_string(w)},
                         {"torque_nm", ws.torque_nm},
                         {"step", ws.step},
                         {"sample_stamp_ns", ws.stamp_ns}};
        e.update(extra);
        event(std::move(e), ws.stamp_ns);
      };
      constexpr std::uint32_t kSelf = wheel_health::kTorqueLost | wheel_health::kTorqueStuck | wheel_health::kDerated |
                                      wheel_health::kDeratePercentMask;
      const std::uint32_t h = ws.health & kSelf;
      if (h != (prev_health[w] & kSelf)) {
        wheel_event(h != 0 ? "wheel_reported" : "wheel_cleared", {{"health", ws.health}});
      }
      const bool is_stale = (ws.health & wheel_health::kCommandStale) != 0;
      if (is_stale && !stale[w] && ws.step > 0) {
        wheel_event(
            "wheel_safe_state",
            {{"last_allocator_status_step", have_as ? nlohmann::json(last_as.step) : nlohmann::json(nullptr)},
             {"last_allocator_status_stamp_ns", have_as ? nlohmann::json(last_as.stamp_ns) : nlohmann::json(nullptr)}});
        zero_logged[w] = false;
      }
      if (!is_stale && stale[w]) {
        // out of the safe state: a fresh command is applied again (after a stop of the allocator, its resumption)
        wheel_event("wheel_commanded", nlohmann::json::object());
      }
      if (is_stale && !zero_logged[w] && std::abs(ws.torque_nm) < 0.5) {
        zero_logged[w] = true;
        wheel_event("wheel_zero_torque", nlohmann::json::object());
      }
      stale[w] = is_stale;
      prev_health[w] = ws.health;
    }
    if (epoch > 0) {
      while (next_fault < faults.size() &&
             now >= epoch + static_cast<int64_t>(std::llround(faults[next_fault].at_s * 1e9))) {
        if (stop_seen || recorder_done) {
          event({{"event", "not_injected"},
                 {"index", next_fault},
                 {"fault", fault_kind_name(faults[next_fault].kind)},
                 {"target", faults[next_fault].target},
                 {"reason", "the run had ended"}},
                now);
          ++failed;
        } else {
          inject(next_fault, now);
        }
        ++next_fault;
      }
    }
    run_pending(now);
    reap_children(now);
    if (now >= next_resources) {
      sample_resources(now);
      next_resources = now + static_cast<int64_t>(ro.resource_interval_s * 1e9);
    }
    if (launcher > 0 && launcher_rc >= 0) {
      break;
    }
    if (ro.attach && (recorder_done || stop_seen)) {
      end_seen_ns = end_seen_ns == 0 ? now : end_seen_ns;
      if (now - end_seen_ns > 3'000'000'000) {
        break;
      }
    }
    if (ro.attach && epoch == 0 && now - t_begin > static_cast<int64_t>(ro.attach_timeout_s * 1e9)) {
      spdlog::error("no run started on domain {} within {:.0f} s", domain, ro.attach_timeout_s);
      break;
    }
    if (dds::ShutdownSignal::requested()) {
      spdlog::error("interrupted: stopping the system");
      if (launcher > 0) {
        kill(launcher, SIGTERM);
        std::this_thread::sleep_for(std::chrono::seconds(8));
        reap_children(now_ns());
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  for (Pending& p : pending) {  // a hung process left stopped would never exit
    if (!p.done && p.what == Pending::What::kCont) {
      kill(p.pid, SIGCONT);
      p.done = true;
    }
  }

  // 4. Nothing may outlive the run: the restarted processes end with the run (RUN_STOP); wait for them, then look
  // for every process of the run still there. Leftovers are reported, then killed by PID.
  const int64_t until = now_ns() + 5'000'000'000;
  for (;;) {
    reap_children(now_ns());
    bool alive = false;
    for (const auto& [pid, p] : procs) {
      alive = alive || (p.spawned && !p.reaped);
    }
    if (!alive || now_ns() > until) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sample_resources(now_ns());
  nlohmann::json leftovers = nlohmann::json::array();
  for (auto& [pid, p] : procs) {
    if (exists(pid) && (!ro.attach || p.spawned) && in_group(pid)) {
      leftovers.push_back({{"pid", pid}, {"service", p.service}, {"state", std::string(1, proc_state(pid))}});
      spdlog::error("{} (pid {}) outlived the run: SIGKILL", p.service, pid);
      kill(pid, SIGKILL);
      if (p.spawned) {
        int st = 0;
        waitpid(pid, &st, 0);
        p.reaped = true;
        p.status = st;
      }
    }
  }
  if (launcher > 0 && launcher_rc < 0) {
    kill(launcher, SIGKILL);
    int st = 0;
    waitpid(launcher, &st, 0);
    launcher_exit = "killed by ev4wd-chaos (" + describe_status(st) + ")";
  }

  nlohmann::json pj = nlohmann::json::array();
  nlohmann::json crashes = nlohmann::json::array();
  for (const auto& [pid, p] : procs) {
    nlohmann::json e = {
        {"pid", pid},
        {"service", p.service},
        {"target", target_of_key(p.service)},
        {"started_by_chaos", p.spawned},
        {"signalled", p.signalled},
        {"samples", p.samples},
        {"rss_kb_first", p.rss_first},
        {"rss_kb_last", p.rss_last},
        {"rss_kb_max", p.rss_max},
        {"rss_kb_base", p.rss_base},
        {"rss_growth_kb", p.rss_base >= 0 ? p.rss_last - p.rss_base : 0},
        {"fd_first", p.fd_first},
        {"fd_last", p.fd_last},
        {"fd_growth", p.fd_base >= 0 ? p.fd_last - p.fd_base : 0},
        {"growth_observed_s", p.rss_base >= 0 ? static_cast<double>(p.last_ns - p.base_ns) * 1e-9 : 0.0},
        {"observed_s", static_cast<double>(p.last_ns - p.first_ns) * 1e-9}};
    if (p.spawned && p.reaped) {
      e["exit"] = describe_status(p.status);
      const bool clean = WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0;
      const bool injected_kill = p.signalled && WIFSIGNALED(p.status);
      if (!clean && !injected_kill) {
        crashes.push_back(e);
      }
    }
    pj.push_back(e);
  }
  // Vanished processes (logged in faults.jsonl as "vanished") are crashes.
  {
    std::ifstream f(out + "/faults.jsonl");
    for (std::string line; std::getline(f, line);) {
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_discarded() && j.value("event", "") == "vanished") {
        crashes.push_back(j);
      }
    }
  }
  nlohmann::json summary = {
      {"campaign", campaign.name},
      {"domain", domain},
      {"run_dir", ro.attach ? nlohmann::json(nullptr) : nlohmann::json(run_dir)},
      {"run_id", fmt::format("{:016x}", run_id)},
      {"run_started", epoch > 0},
      {"dt_s", dt},
      {"faults_planned", faults.size()},
      {"faults_injected", injected},
      {"faults_failed", failed},
      {"launcher_exit", launcher_exit},
      {"launcher_rc", launcher_rc},
      {"leftover_processes", leftovers},
      {"foreign_status_samples", foreign_status},
      {"crashes", crashes},
      {"processes", pj},
      {"allocator_samples_seen", allocator_samples},
      {"allocator_last_status",
       have_as ? nlohmann::json{{"step", last_as.step}, {"stamp_ns", last_as.stamp_ns}} : nlohmann::json(nullptr)},
      {"load_average", {{"start", load_start}, {"end", load_average()}}},
      {"wall_s", static_cast<double>(now_ns() - t_begin) * 1e-9}};
  write_json_file(out + "/chaos.json", summary);
  spdlog::info("campaign {}: {} of {} faults injected, {} failed; {} leftover processes, {} crashes; launcher {}; {}",
               campaign.name, injected, faults.size(), failed, leftovers.size(), crashes.size(), launcher_exit,
               out + "/faults.jsonl");
  return epoch > 0 && failed == 0 ? 0 : 1;
}

}  // namespace ev4wd::chaos

// ev4wd-chaos run: the wiring. The system started (the launcher, supervised by PID in this tool's process group) or
// found (--attach); every millisecond the observers take what DDS says, the scheduler acts, the processes this tool
// started are reaped and, every --resource-interval, /proc is sampled; at the end nothing may outlive the run, and
// OUT/chaos.json sums it up.
#include "run.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "actions.hpp"
#include "observers.hpp"
#include "scheduler.hpp"
#include "sim/summary.hpp"
#include "state.hpp"

namespace ev4wd::chaos {

namespace fs = std::filesystem;
using svc::now_ns;

Pending make_pending(int64_t at_ns, std::size_t fault, Pending::What what, pid_t pid) {
  Pending p;
  p.at_ns = at_ns;
  p.fault = fault;
  p.what = what;
  p.pid = pid;
  return p;
}

std::string target_of_key(const std::string& k) {
  if (k.rfind("wheel/", 0) == 0) {
    return "wheel-" + std::string(kWheelNames[std::stoul(k.substr(6)) % kWheels]);
  }
  return k == "tool/0" ? "recorder" : k.substr(0, k.find('/'));
}

CampaignState::CampaignState(const RunOptions& options, std::string out_dir, std::vector<Fault> planned)
    : ro(options), out(std::move(out_dir)), log(out + "/faults.jsonl"), faults(std::move(planned)) {}

void CampaignState::track(pid_t pid, const std::string& service, bool spawned) {
  if (pid <= 0) {
    return;
  }
  auto [it, fresh] = procs.try_emplace(pid);
  if (fresh) {
    it->second.pid = pid;
    it->second.service = service;
    it->second.spawned = spawned;
  }
}

bool CampaignState::in_group(pid_t pid) const {
  return ro.attach || (pid > 0 && getpgid(pid) == pgid);
}

pid_t CampaignState::pid_of(const std::string& key) const {
  auto it = status.find(key);
  return it == status.end() ? -1 : static_cast<pid_t>(it->second.pid);
}

namespace {

std::string describe_status(int st) {
  return launch::describe_wait_status(st, launch::SignalNames::kAbbreviation);
}

/// The launcher's command line for the campaign's system.
std::vector<std::string> launcher_argv(const Campaign& campaign, const RunOptions& ro, int domain,
                                       const std::string& run_dir) {
  const std::string bin = ro.bin_dir.empty() ? fs::canonical("/proc/self/exe").parent_path().string() : ro.bin_dir;
  std::vector<std::string> largv = {bin + "/ev4wd-launch",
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
  return largv;
}

/// OUT/campaign.json: the campaign as run, with every fault it expanded to.
void write_campaign_json(const Campaign& campaign, const CampaignState& st, int domain,
                         const std::vector<std::string>& largv) {
  nlohmann::json cj = {{"name", campaign.name},
                       {"source", campaign.source},
                       {"system",
                        {{"scenario", campaign.system.scenario},
                         {"strategy", campaign.system.strategy},
                         {"duration_s", campaign.system.duration_s},
                         {"args", campaign.system.args}}},
                       {"domain", domain},
                       {"attach", st.ro.attach},
                       {"launcher_argv", largv},
                       {"faults", nlohmann::json::array()}};
  if (campaign.random) {
    cj["random_seed"] = campaign.random->seed;
  }
  for (std::size_t i = 0; i < st.faults.size(); ++i) {
    nlohmann::json f = to_json(st.faults[i]);
    f["index"] = i;
    cj["faults"].push_back(f);
  }
  write_json_file(st.out + "/campaign.json", cj);
}

/// The launcher this tool started, supervised by PID.
struct Launcher {
  launch::Process process;
  int rc = -1;
  std::string exit = "not started here (attach)";

  void reap(CampaignState& st, int64_t now) {
    if (process.started() && rc < 0 && process.poll()) {
      const int s = process.status();
      rc = WIFEXITED(s) ? WEXITSTATUS(s) : 128 + (WIFSIGNALED(s) ? WTERMSIG(s) : 0);
      exit = describe_status(s);
      st.event({{"event", "launcher_exit"}, {"pid", process.pid()}, {"exit", exit}}, now);
    }
  }
};

/// The restarted processes end with the run (RUN_STOP): up to 5 s for them.
void wait_for_restarted(CampaignState& st, Launcher& launcher) {
  const int64_t until = now_ns() + 5'000'000'000;
  for (;;) {
    reap_restarted(st, now_ns());
    launcher.reap(st, now_ns());
    bool alive = false;
    for (const auto& [pid, p] : st.procs) {
      alive = alive || (p.spawned && !p.reaped);
    }
    if (!alive || now_ns() > until) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

/// Every process of the run still there: reported, then killed by PID.
nlohmann::json kill_leftovers(CampaignState& st) {
  nlohmann::json leftovers = nlohmann::json::array();
  for (auto& [pid, p] : st.procs) {
    if (launch::process_alive(pid) && (!st.ro.attach || p.spawned) && st.in_group(pid)) {
      leftovers.push_back(
          {{"pid", pid}, {"service", p.service}, {"state", std::string(1, launch::process_state(pid))}});
      spdlog::error("{} (pid {}) outlived the run: SIGKILL", p.service, pid);
      kill(pid, SIGKILL);
      if (p.spawned) {
        launch::Process& own = st.restarted.at(pid);
        own.wait();
        p.reaped = true;
        p.status = own.status();
      }
    }
  }
  return leftovers;
}

/// chaos.json "processes": every process seen, its resources and, if this tool started it, its exit; the ones that
/// crashed (neither a clean exit nor the signal this tool sent, or vanished: logged as such) also in `crashes`.
nlohmann::json process_records(const CampaignState& st, nlohmann::json& crashes) {
  nlohmann::json pj = nlohmann::json::array();
  for (const auto& [pid, p] : st.procs) {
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
  std::ifstream f(st.out + "/faults.jsonl");
  for (std::string line; std::getline(f, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.value("event", "") == "vanished") {
      crashes.push_back(j);
    }
  }
  return pj;
}

}  // namespace

int run_campaign(const Campaign& campaign, const RunOptions& ro) {
  dds::ShutdownSignal shutdown;
  fs::create_directories(ro.out_dir);
  const std::string out = fs::absolute(ro.out_dir).string();
  const std::string run_dir = out + "/run";
  int domain = ro.domain >= 0 ? ro.domain : 100 + static_cast<int>(getpid() % 100);
  svc::check_domain_id(domain);
  CampaignState st(ro, out, expand(campaign, 1e-3));
  ResourceSampler resources(st, out + "/resources.csv");

  // The same Cyclone configuration as the system's (the launcher's default in real time), so that this tool's
  // participant finds it.
  if (!ro.dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(ro.dds_config).string()).c_str(), 1);
  } else if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_DEPLOY_DIR) + "/cyclonedds/single-host.xml").c_str(), 1);
  }
  // 1. The system.
  Launcher launcher;
  std::vector<std::string> largv;
  if (!ro.attach) {
    largv = launcher_argv(campaign, ro, domain, run_dir);
    fs::create_directories(run_dir);
    launch::SpawnSpec spec;  // in this tool's process group
    spec.argv = largv;
    spec.output = out + "/launcher.log";
    spec.append = true;
    launcher.process = launch::Process::spawn(spec);
    if (!launcher.process.started()) {
      spdlog::error("cannot start {}", largv[0]);
      return 1;
    }
    spdlog::info("started the system: {} (pid {}, domain {})", largv[0], launcher.process.pid(), domain);
  }
  // Restarted services join this tool's process group, like the launcher and its services: whoever started this
  // tool can end everything with one kill of the group.
  st.pgid = getpgrp();

  // 2. Watching it.
  Observers observers(st, domain);
  Scheduler scheduler(st);
  write_campaign_json(campaign, st, domain, largv);
  int64_t next_resources = 0;
  const int64_t t_begin = now_ns();
  const double load_start = load_average();

  // 3. The loop: every millisecond, until the launcher is gone (or, attached, the recorder is done).
  int64_t end_seen_ns = 0;
  for (;;) {
    const int64_t now = now_ns();
    observers.poll(now);
    scheduler.tick(now);
    reap_restarted(st, now);
    launcher.reap(st, now);
    if (now >= next_resources) {
      resources.sample(now);
      next_resources = now + static_cast<int64_t>(ro.resource_interval_s * 1e9);
    }
    if (launcher.process.started() && launcher.rc >= 0) {
      break;
    }
    if (ro.attach && (st.recorder_done || st.stop_seen)) {
      end_seen_ns = end_seen_ns == 0 ? now : end_seen_ns;
      if (now - end_seen_ns > 3'000'000'000) {
        break;
      }
    }
    if (ro.attach && st.epoch == 0 && now - t_begin > static_cast<int64_t>(ro.attach_timeout_s * 1e9)) {
      spdlog::error("no run started on domain {} within {:.0f} s", domain, ro.attach_timeout_s);
      break;
    }
    if (dds::ShutdownSignal::requested()) {
      spdlog::error("interrupted: stopping the system");
      if (launcher.process.started()) {
        launcher.process.signal(SIGTERM);
        std::this_thread::sleep_for(std::chrono::seconds(8));
        reap_restarted(st, now_ns());
        launcher.reap(st, now_ns());
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  resume_stopped(st);  // a hung process left stopped would never exit

  // 4. Nothing may outlive the run: the restarted processes end with the run (RUN_STOP); wait for them, then look
  // for every process of the run still there. Leftovers are reported, then killed by PID.
  wait_for_restarted(st, launcher);
  resources.sample(now_ns());
  const nlohmann::json leftovers = kill_leftovers(st);
  if (launcher.process.started() && launcher.rc < 0) {
    launcher.process.kill();
    launcher.exit = "killed by ev4wd-chaos (" + describe_status(launcher.process.status()) + ")";
  }

  nlohmann::json crashes = nlohmann::json::array();
  const nlohmann::json pj = process_records(st, crashes);
  nlohmann::json summary = {{"campaign", campaign.name},
                            {"domain", domain},
                            {"run_dir", ro.attach ? nlohmann::json(nullptr) : nlohmann::json(run_dir)},
                            {"run_id", fmt::format("{:016x}", st.run_id)},
                            {"run_started", st.epoch > 0},
                            {"dt_s", st.dt},
                            {"faults_planned", st.faults.size()},
                            {"faults_injected", st.injected},
                            {"faults_failed", st.failed},
                            {"launcher_exit", launcher.exit},
                            {"launcher_rc", launcher.rc},
                            {"leftover_processes", leftovers},
                            {"foreign_status_samples", st.foreign_status},
                            {"crashes", crashes},
                            {"processes", pj},
                            {"allocator_samples_seen", observers.allocator_samples()},
                            {"allocator_last_status", observers.allocator_last_status()},
                            {"load_average", {{"start", load_start}, {"end", load_average()}}},
                            {"wall_s", static_cast<double>(now_ns() - t_begin) * 1e-9}};
  write_json_file(out + "/chaos.json", summary);
  spdlog::info("campaign {}: {} of {} faults injected, {} failed; {} leftover processes, {} crashes; launcher {}; {}",
               campaign.name, st.injected, st.faults.size(), st.failed, leftovers.size(), crashes.size(), launcher.exit,
               out + "/faults.jsonl");
  return st.epoch > 0 && st.failed == 0 ? 0 : 1;
}

}  // namespace ev4wd::chaos

// The launcher's first phase: the options checked and resolved before anything starts; and its two RouDi-only
// modes (--hold-roudi, --roudi-config).
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "alloc/strategy.hpp"
#include "launch/run.hpp"

namespace ev4wd::launch {
namespace {

namespace fs = std::filesystem;
using namespace ev4wd::svc;

/// The largest domain id a governance document can name in Cyclone 0.10 (its parser refuses more).
constexpr int kMaxSecuredDomainId = 230;

}  // namespace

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

int hold_roudi(const LaunchOptions& o) {
  dds::ShutdownSignal signal;
  dds::RoudiOptions ro;
  ro.roudi_exe = o.roudi_exe;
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

int write_roudi_config(const LaunchOptions& o) {
  std::ofstream f(o.roudi_config_out, std::ios::trunc);
  f << dds::roudi_config_toml(dds::roudi_mempools());
  if (!f) {
    spdlog::error("--roudi-config: cannot write {}", o.roudi_config_out);
    return 2;
  }
  return 0;
}

int prepare(Run& run) {
  LaunchOptions& l = run.opt;
  ServiceOptions& o = l.service;
  if (!o.security_dir.empty()) {
    o.security_dir = fs::canonical(o.security_dir).string();
  }
  run.domain_given = o.domain_id >= 0;
  if (run.domain_given) {
    try {
      check_domain_id(o.domain_id);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      return 2;
    }
  }
  if (!run.domain_given && l.attach) {
    spdlog::error("--attach needs --domain: the domain the running services are on");
    return 2;
  }
  if (!run.domain_given) {
    o.domain_id = 100 + static_cast<int>(getpid() % 100);
  }
  if (!o.security_dir.empty() && o.domain_id > kMaxSecuredDomainId) {
    spdlog::error(
        "--secure: domain {} is out of range 0..{} (Cyclone 0.10 reads no larger domain id in a governance "
        "document; docs/security.md)",
        o.domain_id, kMaxSecuredDomainId);
    return 2;
  }
  if (l.bin_dir.empty()) {
    l.bin_dir = fs::canonical("/proc/self/exe").parent_path().string();
  }
  if (!l.dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(l.dds_config).string()).c_str(), 1);
  } else if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    const std::string f = l.deploy_dir + "/cyclonedds/" + (lockstep(o) ? "single-host-batch.xml" : "single-host.xml");
    setenv("CYCLONEDDS_URI", ("file://" + f).c_str(), 1);
  }
  o.wheel_processes = l.hosted ? 1 : 4;
  if (l.one_writer && !l.hosted) {
    spdlog::error("--one-writer needs --hosted-wheels");
    return 2;
  }
  o.wheel_writers = l.one_writer ? 1 : 4;
  std::vector<Kill>& kills = run.kills;
  try {
    for (const std::string& t : l.kill_texts) {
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
  if (!kills.empty() && l.attach) {
    spdlog::error("--kill-wheel needs processes this launcher started (not --attach)");
    return 2;
  }
  if (!kills.empty() && l.hosted) {
    spdlog::error("--kill-wheel needs one process per wheel (without --hosted-wheels)");
    return 2;
  }
  o.recorder = !l.no_recorder;
  run.lock = lockstep(o);

  try {
    run.cfg = make_sim_config(o);
    static_cast<void>(make_strategy(o.strategy, StrategyContext{run.cfg.vehicle, run.cfg.ts_s, run.cfg.map_path,
                                                                run.cfg.strategy_options}));  // refuse unknown names
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  run.steps = steps_total(run.cfg);
  for (const Kill& k : kills) {
    if (k.at_s >= static_cast<double>(run.steps) * run.cfg.ts_s) {
      spdlog::error("--kill-wheel {}@{}: after the end of the run ({:.3f} s)", kWheelNames[k.wheel], k.at_s,
                    static_cast<double>(run.steps) * run.cfg.ts_s);
      return 2;
    }
  }
  if (l.timeout_s <= 0.0) {
    l.timeout_s = run.lock ? 900.0 : run.cfg.maneuver.duration_s + 60.0;
  }
  fs::create_directories(l.out_dir + "/logs");
  fs::remove(l.out_dir + "/summary.json");
  run.logs = fs::absolute(l.out_dir + "/logs").string();
  // What the services write at their end and this launcher merges: never a previous run's (a killed wheel writes
  // no statistics).
  for (const auto& entry : fs::directory_iterator(run.logs)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind("rt-wheel-", 0) == 0 || n.rfind("rt-report-", 0) == 0 || n.rfind("allocator-", 0) == 0) {
      fs::remove(entry.path());
    }
  }
  return 0;
}

}  // namespace ev4wd::launch

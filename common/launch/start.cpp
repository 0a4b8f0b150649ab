// The launcher's start phase: the service processes of the run, their command lines (the options every service
// shares, and each one's own), spawned and supervised by PID (launch/process.hpp).
#include <signal.h>
#include <sys/wait.h>

#include <filesystem>

#include "launch/run.hpp"

namespace ev4wd::launch {
namespace {

namespace fs = std::filesystem;
using namespace ev4wd::svc;

/// The options every service of the run is started with.
std::vector<std::string> common_argv(const Run& run, const std::string& exe, const std::string& name) {
  const ServiceOptions& o = run.opt.service;
  const bool lock = run.lock;
  const std::string& logs = run.logs;
  const std::vector<std::string>& dds_rt_threads = run.opt.dds_rt_threads;
  std::vector<std::string> a{run.opt.bin_dir + "/" + exe,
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
                             std::to_string(run.run_id),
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
}

/// Adds the service `name` (executable `exe`) with its own options `extra`.
void add(Run& run, const std::string& exe, const std::string& name, const std::vector<std::string>& extra) {
  Child c;
  c.name = name;
  c.argv = common_argv(run, exe, name);
  c.argv.insert(c.argv.end(), extra.begin(), extra.end());
  run.children.push_back(std::move(c));
}

}  // namespace

bool child_ok(const Child& c) {
  return c.process.exited() && !c.process.killed_after_timeout() && c.process.exited_cleanly();
}

std::string describe(const Child& c) {
  const Process& p = c.process;
  if (!p.exited()) {
    return "running";
  }
  if (p.killed_after_timeout()) {
    return "killed (SIGKILL after timeout)";
  }
  if (c.injected && WIFSIGNALED(p.status()) && WTERMSIG(p.status()) == SIGKILL) {
    return "killed by fault injection (--kill-wheel)";
  }
  return describe_wait_status(p.status());
}

int reap(std::vector<Child>& children) {
  for (std::size_t i = 0; i < children.size(); ++i) {
    Child& c = children[i];
    if (c.process.started() && !c.process.exited() && c.process.poll() && !c.injected) {
      return static_cast<int>(i);  // one at a time: the caller decides for each
    }
  }
  return -1;
}

Child* child_of(Run& run, const std::string& k) {
  const std::string name = k == "plant/0"       ? "plant"
                           : k == "motion/0"    ? "motion"
                           : k == "allocator/0" ? "allocator"
                           : k == "tool/0"      ? "recorder"
                           : run.opt.hosted     ? "wheel-flfrrlrr"
                                                : "wheel-" + std::string(kWheelNames[std::stoul(k.substr(6))]);
  for (Child& c : run.children) {
    if (c.name == name) {
      return &c;
    }
  }
  return nullptr;
}

void start(Run& run) {
  const LaunchOptions& l = run.opt;
  const bool lock = run.lock;
  const std::string& logs = run.logs;
  // Real-time phases within the 1 ms period: wheels publish at 0 and the allocator answers at once; the plant
  // integrates at 500 us with the torques of the step, motion follows the new vehicle state at 600 us.
  if (!l.no_recorder) {
    add(run, "ev4wd-recorder", "recorder",
        {"--out", fs::absolute(l.out_dir).string(), "--trace-every", std::to_string(l.trace_every)});
    if (l.no_trace) {
      run.children.back().argv.push_back("--no-trace");
    }
  }
  add(run, "ev4wd-plant", "plant", lock ? std::vector<std::string>{} : std::vector<std::string>{"--phase-us", "500"});
  add(run, "ev4wd-motion", "motion", lock ? std::vector<std::string>{} : std::vector<std::string>{"--phase-us", "600"});
  add(run, "ev4wd-allocator", "allocator",
      {"--diagnostics-file", logs + "/allocator-diagnostics.json", "--wheel-losses-file",
       logs + "/allocator-wheels.json", "--degraded-policy", l.degraded_policy, "--wake", l.allocator_wake});
  if (l.hosted) {
    add(run, "ev4wd-wheel", "wheel-flfrrlrr",
        {"--wheel", "fl,fr,rl,rr", "--stats-file", logs + "/rt-wheel-flfrrlrr.json"});
    if (l.one_writer) {
      run.children.back().argv.push_back("--one-writer");
    }
  } else {
    for (std::size_t w = 0; w < kWheels; ++w) {
      const std::string n(kWheelNames[w]);
      add(run, "ev4wd-wheel", "wheel-" + n, {"--wheel", n, "--stats-file", logs + "/rt-wheel-" + n + ".json"});
      for (Kill& k : run.kills) {
        k.child = k.wheel == w ? run.children.size() - 1 : k.child;
      }
    }
  }
  if (l.attach) {
    run.children.clear();  // running already: nothing to start, nothing to stop
  }

  run.t_launch = std::chrono::steady_clock::now();
  run.start.run_id = run.run_id;
  for (Child& c : run.children) {
    SpawnSpec spec;
    spec.argv = c.argv;
    spec.output = logs + "/" + c.name + ".console";
    c.process = Process::spawn(spec);
    if (!c.process.started()) {
      spdlog::error("cannot start {}: {}", c.argv[0], c.process.error());
      throw std::runtime_error("spawn failed");
    }
    spdlog::debug("started {} (pid {})", c.name, c.process.pid());
  }
  spdlog::info("{} processes started on domain {} ({}, transport {}), run id {:016x}, {} steps of {} with {}, mode {}",
               run.children.size(), l.service.domain_id, std::getenv("CYCLONEDDS_URI"), l.service.transport, run.run_id,
               run.steps, run.cfg.maneuver.name, l.service.strategy, l.service.mode);
}

}  // namespace ev4wd::launch

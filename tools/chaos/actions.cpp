#include "actions.hpp"

#include <signal.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "control/wheel_fault.hpp"

namespace ev4wd::chaos {
namespace {

namespace fs = std::filesystem;

int64_t after(int64_t now, double s) {
  return now + static_cast<int64_t>(s * 1e9);
}

/// The wheel fault of `f` as the SIGRTMIN+3 value the wheel service decodes.
sigval wheel_fault_value(const Fault& f, WheelFaultKind kind) {
  WheelFault wf;
  wf.kind = kind;
  wf.fraction = kind == WheelFaultKind::kNone ? wf.fraction : f.fraction;
  wf.wheel_mask = 1U << wheel_index(f.target);
  sigval v{};
  v.sival_int = encode_wheel_fault(wf);
  return v;
}

}  // namespace

void inject(CampaignState& st, std::size_t i, int64_t now) {
  const Fault& f = st.faults[i];
  const std::string key = service_key(f.target);
  const pid_t pid = st.pid_of(key);
  nlohmann::json e = {{"event", "inject"},  {"index", i},     {"fault", fault_kind_name(f.kind)},
                      {"target", f.target}, {"service", key}, {"pid", pid},
                      {"at_s", f.at_s}};
  if (pid <= 0 || !launch::process_alive(pid) || !st.in_group(pid)) {
    e["event"] = "inject_failed";
    e["reason"] = pid <= 0                      ? "no process known for the service (no ServiceStatus)"
                  : !launch::process_alive(pid) ? "process not running"
                                                : "process not in this tool's process group (another system)";
    ++st.failed;
    spdlog::error("fault {} ({} {}): {}", i, fault_kind_name(f.kind), f.target, e["reason"].get<std::string>());
    st.event(e, now);
    return;
  }
  int rc = 0;
  switch (f.kind) {
    case FaultKind::kKill:
      rc = kill(pid, SIGKILL);
      e["signal"] = "SIGKILL";
      st.procs[pid].signalled = true;
      break;
    case FaultKind::kTerm:
      rc = kill(pid, SIGTERM);
      e["signal"] = "SIGTERM";
      st.procs[pid].signalled = true;
      break;
    case FaultKind::kStop:
      rc = kill(pid, SIGSTOP);
      e["signal"] = "SIGSTOP";
      e["duration_s"] = f.duration_s;
      st.pending.push_back(make_pending(after(now, f.duration_s), i, Pending::What::kCont, pid));
      break;
    case FaultKind::kRestart: {
      const std::string proc = "/proc/" + std::to_string(pid);
      Pending p = make_pending(after(now, f.duration_s), i, Pending::What::kSpawn, pid);
      p.argv = launch::read_nul_list(proc + "/cmdline");
      p.env = launch::read_nul_list(proc + "/environ");
      std::error_code ec;
      p.cwd = fs::read_symlink(proc + "/cwd", ec).string();
      rc = kill(pid, SIGKILL);
      e["signal"] = "SIGKILL";
      e["restart_delay_s"] = f.duration_s;
      st.procs[pid].signalled = true;
      if (p.argv.empty()) {
        e["restart_failed"] = "cannot read the command line";
      } else {
        st.pending.push_back(std::move(p));
      }
      break;
    }
    case FaultKind::kTorqueLost:
    case FaultKind::kTorqueStuck:
    case FaultKind::kDerate: {
      const sigval v = wheel_fault_value(f, f.kind == FaultKind::kTorqueLost    ? WheelFaultKind::kTorqueLost
                                            : f.kind == FaultKind::kTorqueStuck ? WheelFaultKind::kTorqueStuck
                                                                                : WheelFaultKind::kDerated);
      rc = sigqueue(pid, wheel_fault_signal(), v);
      e["signal"] = fmt::format("SIGRTMIN+3 value {}", v.sival_int);
      e["duration_s"] = f.duration_s;
      if (f.kind == FaultKind::kDerate) {
        e["fraction"] = f.fraction;
      }
      if (f.duration_s > 0.0) {
        st.pending.push_back(make_pending(after(now, f.duration_s), i, Pending::What::kClear, pid));
      }
      break;
    }
  }
  if (rc != 0) {
    e["event"] = "inject_failed";
    e["reason"] = std::strerror(errno);
    ++st.failed;
  } else {
    ++st.injected;
  }
  spdlog::info("fault {}: {} {} (pid {}) at {:.3f} s", i, fault_kind_name(f.kind), f.target, pid,
               st.epoch > 0 ? static_cast<double>(now - st.epoch) * 1e-9 : 0.0);
  st.event(e, now);
}

void perform(CampaignState& st, Pending& p, int64_t now) {
  p.done = true;
  const Fault& f = st.faults[p.fault];
  nlohmann::json e = {
      {"index", p.fault}, {"fault", fault_kind_name(f.kind)}, {"target", f.target}, {"service", service_key(f.target)}};
  if (p.what == Pending::What::kCont) {
    kill(p.pid, SIGCONT);
    e["event"] = "resume";
    e["pid"] = p.pid;
    e["signal"] = "SIGCONT";
  } else if (p.what == Pending::What::kClear) {
    const sigval v = wheel_fault_value(f, WheelFaultKind::kNone);
    const pid_t pid = st.pid_of(service_key(f.target));
    sigqueue(pid > 0 ? pid : p.pid, wheel_fault_signal(), v);
    e["event"] = "clear";
    e["pid"] = pid > 0 ? pid : p.pid;
  } else {
    // The command line, environment and working directory /proc gave: what a supervisor restarting the service
    // would use; in this tool's process group.
    launch::SpawnSpec spec;
    spec.argv = p.argv;
    spec.env = p.env;
    spec.output = fmt::format("{}/restarted-{}.console", st.out, f.target);
    spec.append = true;
    spec.cwd = p.cwd;
    spec.process_group = st.pgid;
    launch::Process fresh = launch::Process::spawn(spec);
    e["event"] = "restart";
    e["pid"] = fresh.started() ? fresh.pid() : -1;
    e["previous_pid"] = p.pid;
    if (fresh.started()) {
      st.track(fresh.pid(), service_key(f.target), true);
      const pid_t pid = fresh.pid();
      st.restarted.emplace(pid, std::move(fresh));
    } else {
      e["event"] = "restart_failed";
      ++st.failed;
    }
  }
  st.event(e, now);
}

void resume_stopped(CampaignState& st) {
  for (Pending& p : st.pending) {
    if (!p.done && p.what == Pending::What::kCont) {
      kill(p.pid, SIGCONT);
      p.done = true;
    }
  }
}

void reap_restarted(CampaignState& st, int64_t now) {
  for (auto& [pid, process] : st.restarted) {
    Proc& p = st.procs[pid];
    if (!p.reaped && process.poll()) {
      p.reaped = true;
      p.status = process.status();
      st.event({{"event", "reaped"},
                {"pid", pid},
                {"service", p.service},
                {"target", target_of_key(p.service)},
                {"exit", launch::describe_wait_status(p.status, launch::SignalNames::kAbbreviation)}},
               now);
    }
  }
}

}  // namespace ev4wd::chaos

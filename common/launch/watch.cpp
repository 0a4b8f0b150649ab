// The launcher's watch phase: from RUN_START until the recorder is done. Every service's heartbeat (ServiceStatus
// every 50 ms while it runs), the lockstep progress watchdog, --kill-wheel's SIGKILL by PID, unexpected exits,
// interruption and --timeout; each run fault ends the watch with its reason (run.run_fault).
#include <signal.h>

#include <cmath>
#include <thread>

#include "launch/run.hpp"

namespace ev4wd::launch {
namespace {

using namespace ev4wd::svc;

bool killed_key(const Run& run, const std::string& k) {
  for (const Kill& x : run.kills) {
    if (x.done && k == "wheel/" + std::to_string(x.wheel)) {
      return true;
    }
  }
  return false;
}

/// Gone, and no new process took over.
bool exited_key(Run& run, const std::string& k) {
  const Child* c = child_of(run, k);
  return c != nullptr && c->process.exited() && run.status[k].s.pid == c->process.pid();
}

[[noreturn]] void fault(Run& run, std::string what) {
  run.run_fault = std::move(what);
  throw std::runtime_error(run.run_fault);
}

/// Every service but the recorder done: give the recorder a moment for the last samples, then tell it to finish
/// with what it has (it reports missing samples loudly).
struct RecorderNudge {
  std::chrono::steady_clock::time_point others_done_at{};
  bool stop_sent = false;

  void check(Run& run) {
    bool others_done = true;
    for (const auto& k : run.expected) {
      if (k != "tool/0" && !killed_key(run, k) && !exited_key(run, k)) {
        auto s = run.status.find(k);
        others_done = others_done && s != run.status.end() && s->second.s.state >= ev4wd_SERVICE_DONE;
      }
    }
    if (others_done && others_done_at == std::chrono::steady_clock::time_point{}) {
      others_done_at = std::chrono::steady_clock::now();
    }
    if (others_done && !stop_sent && std::chrono::steady_clock::now() - others_done_at > std::chrono::seconds(2)) {
      spdlog::warn("every service is done but the recorder: RUN_STOP");
      ev4wd_RunControl stop = run.start;
      stop.command = ev4wd_RUN_STOP;
      stop.stamp_ns = now_ns();
      run.control->run_writer.write(stop);
      run.control->run_writer.flush();
      stop_sent = true;
    }
  }
};

nlohmann::json hang_json(const Run& run, const std::string& k, pid_t pid, int64_t silent_ns, int64_t now_n) {
  return {{"service", k},
          {"pid", pid},
          {"silent_ms", static_cast<double>(silent_ns) * 1e-6},
          {"seen_at_s", static_cast<double>(now_n - run.epoch_ns) * 1e-9}};
}

/// Liveness of every service: its heartbeat must keep coming.
void check_heartbeats(Run& run, int64_t now_n) {
  const bool lock = run.lock;
  for (const auto& k : run.expected) {
    Seen& seen = run.status[k];
    const Child* c = child_of(run, k);
    if (killed_key(run, k) || exited_key(run, k) || seen.s.state >= ev4wd_SERVICE_DONE) {
      continue;
    }
    const int64_t silent_ns = now_n - seen.rx_ns;
    const pid_t pid = seen.s.pid != 0 ? static_cast<pid_t>(seen.s.pid) : (c != nullptr ? c->process.pid() : -1);
    // Lockstep: silence alone is judged after twice the progress watchdog's time, so that the watchdog, which
    // names what every service waits for, speaks first.
    const int64_t bound_ns =
        static_cast<int64_t>((lock ? 2.0 * run.opt.progress_timeout_s : run.opt.hang_timeout_s) * 1e9);
    if (silent_ns <= bound_ns) {
      seen.hung = false;
      continue;
    }
    const char st = pid > 0 ? process_state(pid) : '?';
    const bool stopped = st == 'T' || st == 't';
    if (!lock && !stopped && silent_ns <= 5 * bound_ns) {
      continue;  // running or sleeping but late: a loaded machine; 5x the bound before it counts as hung
    }
    const std::string what =
        fmt::format("{} (pid {}) hung: no ServiceStatus for {:.0f} ms (process state {}{})", c != nullptr ? c->name : k,
                    pid, static_cast<double>(silent_ns) * 1e-6, st, stopped ? ": stopped" : "");
    if (!lock && k.rfind("wheel/", 0) == 0) {
      if (!seen.hung) {
        seen.hung = true;  // real time survives a wheel: the allocator leaves it out; reported once per episode
        spdlog::error("{}: the run goes on over the wheels left", what);
        run.hangs.push_back(hang_json(run, k, pid, silent_ns, now_n));
      }
      continue;
    }
    run.hangs.push_back(hang_json(run, k, pid, silent_ns, now_n));
    fault(run, what);
  }
}

/// Lockstep progress watchdog: some service must complete a step within --progress-timeout.
struct ProgressWatchdog {
  std::uint64_t progress = 0;
  int64_t progress_ns = now_ns();

  void check(Run& run, int64_t now_n) {
    std::uint64_t p = 0;
    for (const auto& [k, seen] : run.status) {
      p += seen.s.last_step_done;
    }
    if (p != progress) {
      progress = p;
      progress_ns = now_n;
      return;
    }
    if (now_n - progress_ns <= static_cast<int64_t>(run.opt.progress_timeout_s * 1e9)) {
      return;
    }
    std::string where;
    for (const auto& k : run.expected) {
      const Seen& seen = run.status[k];
      const double silent_s = static_cast<double>(now_n - seen.rx_ns) * 1e-9;
      const pid_t pid = static_cast<pid_t>(seen.s.pid);
      const std::string quiet = silent_s > 1.0 ? fmt::format(" (no ServiceStatus for {:.1f} s, pid {} state {})",
                                                             silent_s, pid, pid > 0 ? process_state(pid) : '?')
                                               : std::string();
      where += fmt::format(
          "; {}{} at step {}{}", k, quiet, seen.s.last_step_done,
          seen.s.state >= ev4wd_SERVICE_DONE
              ? " (done)"
              : (seen.s.waiting_for != 0 ? ", waiting for " + waiting::describe(seen.s.waiting_for) : std::string()));
    }
    fault(run, fmt::format("lockstep: no step completed for {:.1f} s (progress watchdog){}",
                           static_cast<double>(now_n - progress_ns) * 1e-9, where));
  }
};

/// Fault injection: SIGKILL by PID, at t = at_s of the run.
void inject_kills(Run& run) {
  for (Kill& k : run.kills) {
    if (k.done || now_ns() < run.epoch_ns + static_cast<int64_t>(std::llround(k.at_s * 1e9))) {
      continue;
    }
    Child& c = run.children[k.child];
    c.injected = true;
    c.process.signal(SIGKILL);
    k.killed_ns = now_ns();
    k.done = true;
    spdlog::warn("fault injection: SIGKILL to {} (pid {}) at t = {:.4f} s of the run", c.name, c.process.pid(),
                 static_cast<double>(k.killed_ns - run.epoch_ns) * 1e-9);
    if (run.lock) {
      // A lockstep run cannot go on without a wheel (the launcher knows by PID; no liveliness involved).
      const std::uint64_t at = run.status.count("allocator/0") != 0 ? run.status["allocator/0"].s.last_step_done : 0;
      run.lockstep_fault = fmt::format(
          "lockstep: {} was killed (--kill-wheel {}@{}) with the allocator at step {}: a lockstep run needs "
          "every wheel and cannot go on (run FAULT). Reallocation over the wheels left is real time only "
          "(--mode realtime)",
          c.name, kWheelNames[k.wheel], k.at_s, at);
      fault(run, run.lockstep_fault);
    }
  }
}

/// A process that exited during the run.
void check_exits(Run& run) {
  const int gone = reap(run.children);
  if (gone < 0) {
    return;
  }
  Child& c = run.children[static_cast<std::size_t>(gone)];
  const bool wheel = c.name.rfind("wheel-", 0) == 0;
  if (!run.lock && !run.opt.hosted && wheel) {
    // Real time survives a wheel: the allocator reallocates over the wheels left, the plant and the recorder
    // go on without it. Not an experiment: the launcher still exits 1, with the run recorded.
    c.tolerated = true;
    c.exited_ns = now_ns();
    spdlog::error("{} exited during the run ({}; see {}/{}.log): the run goes on over the wheels left", c.name,
                  describe(c), run.logs, c.name);
    return;
  }
  fault(run, c.name + " exited during the run (" + describe(c) + "; see " + run.logs + "/" + c.name + ".log)" +
                 (run.lock && wheel ? ": a lockstep run needs every wheel (run FAULT; only real time reallocates "
                                      "over the wheels left)"
                                    : ""));
}

}  // namespace

void watch(Run& run) {
  auto last_log = run.t_run;
  RecorderNudge nudge;
  ProgressWatchdog progress;
  const std::string done_key = run.opt.no_recorder ? "plant/0" : "tool/0";
  for (;;) {
    poll_status(run);
    const int64_t now_n = now_ns();
    nudge.check(run);
    const auto it = run.status.find(done_key);
    if (it != run.status.end() &&
        (it->second.s.state == ev4wd_SERVICE_DONE || it->second.s.state == ev4wd_SERVICE_FAULT)) {
      run.recorder_done = it->second.s.state == ev4wd_SERVICE_DONE;
      run.recorder_finished = true;
      break;
    }
    check_heartbeats(run, now_n);
    if (run.lock) {
      progress.check(run, now_n);
    }
    inject_kills(run);
    check_exits(run);
    if (dds::ShutdownSignal::requested()) {
      fault(run, "interrupted");
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - run.t_run > std::chrono::duration<double>(run.opt.timeout_s)) {
      fault(run, fmt::format("run not finished after {:.0f} s (--timeout)", run.opt.timeout_s));
    }
    if (now - last_log > std::chrono::seconds(10)) {
      last_log = now;
      spdlog::info("recorder at step {} of {}", it == run.status.end() ? 0 : it->second.s.last_step_done, run.steps);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  for (const auto& [k, seen] : run.status) {
    if (seen.s.state == ev4wd_SERVICE_FAULT) {
      spdlog::error("{} reported FAULT (code {}) at step {}", k, seen.s.fault_code, seen.s.last_step_done);
      run.rc = 1;
    }
  }
}

}  // namespace ev4wd::launch

// The run protocol around the watch: the discovery barrier (every service READY on ServiceStatus), RUN_START (the
// run's epoch), and the stop (RUN_STOP, the recorder's last summary, every process stopped by PID and reaped).
#include <signal.h>
#include <sys/wait.h>

#include <fstream>
#include <thread>

#include "launch/run.hpp"

namespace ev4wd::launch {
namespace {

using namespace ev4wd::svc;

std::string key(ev4wd_ServiceRole role, std::uint16_t index) {
  static const char* names[] = {"plant", "motion", "allocator", "wheel", "tool"};
  return std::string(names[role]) + "/" + std::to_string(index);
}

/// The last line of a service's log that says what it waits for, or an error.
std::string log_tail(const Run& run, const std::string& name) {
  std::ifstream f(run.logs + "/" + name + ".log");
  std::string line;
  std::string last;
  while (std::getline(f, line)) {
    if (line.find("waiting for") != std::string::npos || line.find("[error]") != std::string::npos) {
      last = line;
    }
  }
  return last;
}

bool all_in(const Run& run, ev4wd_ServiceState st) {
  for (const auto& k : run.expected) {
    auto it = run.status.find(k);
    if (it == run.status.end() || it->second.s.state < st) {
      return false;
    }
  }
  return true;
}

}  // namespace

void poll_status(Run& run) {
  ev4wd_ServiceStatus s{};
  while (run.control->status_reader.take_one(s) == 1) {
    // Attached services were started without --run-id: they say run 0 until they take this launcher's RUN_START.
    if ((s.run_id != run.run_id && !(run.opt.attach && s.run_id == 0)) || s.role > ev4wd_ROLE_TOOL) {
      ++run.foreign_status;  // another run's service on this domain (run isolation): ignored, counted
      continue;
    }
    const std::string k = key(s.role, s.index);
    Seen& seen = run.status[k];
    if (seen.s.pid != 0 && s.pid != 0 && s.pid != seen.s.pid) {
      // A new process for this service (a restart by hand or by systemd, with the original's command line).
      const double at_s = run.run_started ? static_cast<double>(now_ns() - run.epoch_ns) * 1e-9 : 0.0;
      spdlog::warn("{}: a new process (pid {}, was {}) joined{}", k, s.pid, seen.s.pid,
                   s.joined_at_step > 0 ? fmt::format(" at step {}", s.joined_at_step) : std::string());
      run.rejoins.push_back({{"service", k},
                             {"pid", s.pid},
                             {"previous_pid", seen.s.pid},
                             {"joined_at_step", s.joined_at_step},
                             {"seen_at_s", at_s}});
    }
    if (s.joined_at_step > seen.s.joined_at_step) {
      for (auto& r : run.rejoins) {  // a new process says at which step it joined once its run loop starts
        if (r["pid"].get<std::int64_t>() == s.pid) {
          r["joined_at_step"] = s.joined_at_step;
        }
      }
    }
    seen.s = s;
    seen.rx_ns = now_ns();
  }
}

void barrier(Run& run) {
  run.expected = {"plant/0", "motion/0", "allocator/0", "wheel/0", "wheel/1", "wheel/2", "wheel/3", "tool/0"};
  if (run.opt.no_recorder) {
    run.expected.pop_back();
  }
  const auto t_disc = std::chrono::steady_clock::now();
  while (!all_in(run, ev4wd_SERVICE_READY)) {
    poll_status(run);
    const int gone = reap(run.children);
    if (gone >= 0) {
      const Child& c = run.children[static_cast<std::size_t>(gone)];
      throw std::runtime_error(c.name + " exited during start-up (" + describe(c) + "; see " + run.logs + "/" + c.name +
                               ".log)");
    }
    if (dds::ShutdownSignal::requested()) {
      throw std::runtime_error("interrupted");
    }
    if (std::chrono::steady_clock::now() - t_disc > std::chrono::seconds(60)) {
      std::string missing;
      for (const auto& k : run.expected) {
        if (run.status.find(k) == run.status.end() || run.status[k].s.state < ev4wd_SERVICE_READY) {
          const Child* c = child_of(run, k);
          const std::string tail = c == nullptr ? "" : log_tail(run, c->name);
          missing += "\n  " + k +
                     (c == nullptr ? "" : " (" + c->name + ", pid " + std::to_string(c->process.pid()) + ")") +
                     (tail.empty() ? ": no ServiceStatus READY" : ": " + tail);
        }
      }
      throw std::runtime_error("discovery not complete after 60 s; not ready:" + missing);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  run.ready_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.t_launch).count();
  spdlog::info("all services READY after {:.2f} s ({:.2f} s after the launch{})",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_disc).count(), run.ready_s,
               run.opt.service.security_dir.empty() ? "" : ", secured");
}

void run_start(Run& run) {
  ev4wd_RunControl& start = run.start;
  start.stamp_ns = now_ns() + (run.lock ? 0 : 200'000'000);  // real time: the common epoch of every timer
  start.command = ev4wd_RUN_START;
  start.clock = run.lock ? ev4wd_LOCKSTEP_CLOCK : ev4wd_REALTIME_CLOCK;
  start.first_step = 0;
  start.last_step = run.steps - 1;
  start.dt_s = run.cfg.ts_s;
  run.control->run_writer.write(start);
  run.control->run_writer.flush();
  run.t_run = std::chrono::steady_clock::now();
  run.run_started = true;
  run.epoch_ns = run.lock ? now_ns() : start.stamp_ns;
  for (auto& [k, seen] : run.status) {
    seen.rx_ns = std::max(seen.rx_ns, run.epoch_ns);  // silence is counted from the start of the run
  }
}

void stop(Run& run) {
  if (run.run_started) {
    run.run_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.t_run).count();
  }
  // RUN_STOP to everyone; a recorder still recording writes its summary of what it has (bounded wait).
  if (run.control) {
    try {
      run.start.command = ev4wd_RUN_STOP;
      run.start.stamp_ns = now_ns();
      run.control->run_writer.write(run.start);
      run.control->run_writer.flush();
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
      while (run.run_started && !run.recorder_finished && !run.opt.no_recorder &&
             std::chrono::steady_clock::now() < until) {
        ev4wd_ServiceStatus s{};
        while (run.control->status_reader.take_one(s) == 1) {
          if (s.run_id == run.run_id && s.role == ev4wd_ROLE_TOOL &&
              (s.state == ev4wd_SERVICE_DONE || s.state == ev4wd_SERVICE_FAULT)) {
            run.recorder_finished = true;
          }
        }
        const Child* rec = run.children.empty() ? nullptr : &run.children.front();
        if (rec != nullptr && rec->name == "recorder" && rec->process.exited()) {
          break;
        }
        reap(run.children);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    } catch (const std::exception& e) {
      spdlog::error("RUN_STOP: {}", e.what());
    }
  }
  // Every process stopped by PID (SIGTERM, SIGKILL after --stop-grace) and reaped.
  std::vector<Process*> procs;
  for (Child& c : run.children) {
    procs.push_back(&c.process);
  }
  for (const Process* p : stop_all(procs, std::chrono::duration<double>(run.opt.stop_grace_s))) {
    for (const Child& c : run.children) {
      if (&c.process == p) {
        spdlog::error("{} (pid {}) did not stop within {:.0f} s: SIGKILL", c.name, p->pid(), run.opt.stop_grace_s);
      }
    }
  }
  for (const Child& c : run.children) {
    const Process& p = c.process;
    if (c.injected && p.exited() && !p.killed_after_timeout() && WIFSIGNALED(p.status()) &&
        WTERMSIG(p.status()) == SIGKILL) {
      spdlog::info("{} (pid {}): {}", c.name, p.pid(), describe(c));
    } else if (!child_ok(c)) {
      spdlog::error("{} (pid {}): {}; log {}/{}.log", c.name, p.pid(), describe(c), run.logs, c.name);
      run.rc = 1;
    }
  }
  if (!run.recorder_done) {
    run.rc = 1;
  }
}

}  // namespace ev4wd::launch

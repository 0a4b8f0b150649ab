#include "runtime/realtime.hpp"

#include <dirent.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>

#include "core/names.hpp"
#include "dds/thread_config.hpp"
#include "runtime/shell.hpp"
#include "sim/summary.hpp"

namespace ev4wd::svc {

namespace {

/// Touches `bytes` of the calling thread's stack (below this frame), so that the loop never faults a stack page in.
[[gnu::noinline]] std::size_t prefault_stack(std::size_t bytes) {
  volatile unsigned char buf[kPrefaultStackBytes];
  const std::size_t n = bytes < sizeof(buf) ? bytes : sizeof(buf);
  for (std::size_t i = 0; i < n; i += 4096) {
    buf[i] = 0;
  }
  return n;
}

/// Grows the heap by `bytes` and gives them back to malloc (not to the kernel: trimming is off), so that the
/// allocations the loop makes while its writers' histories fill (Cyclone's serdata, KEEP_LAST 2000) are served from
/// pages locked and present, not from new ones the loop would fault in.
std::size_t prefault_heap(std::size_t bytes) {
  auto* p = static_cast<unsigned char*>(std::malloc(bytes));
  if (p == nullptr) {
    return 0;
  }
  volatile unsigned char* v = p;
  for (std::size_t i = 0; i < bytes; i += 4096) {
    v[i] = 0;
  }
  std::free(p);
  return bytes;
}

void raise_dds_threads(const ServiceOptions& o, int priority, RealtimeGrant& g) {
  for (const auto& [tid, name] : dds::process_threads()) {
    if (std::find(o.dds_rt_threads.begin(), o.dds_rt_threads.end(), name) == o.dds_rt_threads.end()) {
      continue;
    }
    RealtimeGrant::DdsThread t;
    t.name = name;
    t.tid = tid;
    t.priority_asked = priority;
    sched_param sp{};
    sp.sched_priority = priority;
    t.granted = sched_setscheduler(tid, SCHED_FIFO, &sp) == 0;
    if (!t.granted) {
      t.error = std::strerror(errno);
    }
    g.dds_threads.push_back(t);
  }
  std::string granted;
  std::string refused;
  for (const auto& t : g.dds_threads) {
    std::string& list = t.granted ? granted : refused;
    list += (list.empty() ? "" : " ") + t.name;
  }
  if (!refused.empty()) {
    spdlog::warn("Cyclone DDS threads SCHED_FIFO {} refused ({}): {}", priority, g.dds_threads.front().error, refused);
  }
  spdlog::info("Cyclone DDS threads SCHED_FIFO {}: {}", priority, granted.empty() ? "none" : granted);
}

}  // namespace

RealtimeGrant lock_memory(const ServiceOptions& o) {
  RealtimeGrant g;
  if (o.rt_priority > 0) {
    // Locked memory: no page of the process is paged out, and every future mapping is faulted in when it is made
    // (not when the loop first touches it). Freed heap stays with the process.
    g.memory_lock_asked = true;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      g.memory_locked = true;
      mallopt(M_TRIM_THRESHOLD, -1);
      mallopt(M_MMAP_MAX, 0);
      g.prefaulted_heap_bytes = prefault_heap(kPrefaultHeapBytes);
      spdlog::info("memory locked (mlockall), {} MiB of heap pre-faulted", g.prefaulted_heap_bytes >> 20U);
    } else {
      g.memory_lock_error = std::strerror(errno);
      spdlog::warn("mlockall refused ({}): memory not locked, the loop may page-fault", g.memory_lock_error);
    }
  }
  return g;
}

void use_one_heap(const ServiceOptions& o) {
  if (o.rt_priority > 0) {
    mallopt(M_ARENA_MAX, 1);
  }
}

RealtimeGrant apply_realtime(const ServiceOptions& o, RealtimeGrant g) {
  g.priority_asked = o.rt_priority;
  g.cpu_asked = o.cpu;
  if (o.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = o.rt_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    g.fifo_granted = rc == 0;
    if (rc == 0) {
      spdlog::info("SCHED_FIFO priority {} granted", o.rt_priority);
    } else {
      g.fifo_error = std::strerror(rc);
      spdlog::warn("SCHED_FIFO priority {} refused ({}): running with normal scheduling", o.rt_priority, g.fifo_error);
    }
    g.prefaulted_stack_bytes = prefault_stack(kPrefaultStackBytes);
  }
  const int dds_priority = o.dds_rt_priority < 0 ? o.rt_priority : o.dds_rt_priority;
  if (dds_priority > 0) {
    g.dds_priority_asked = dds_priority;
    g.dds_threads_asked = o.dds_rt_threads;
    raise_dds_threads(o, dds_priority, g);
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(o.cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    g.cpu_granted = rc == 0;
    if (rc == 0) {
      spdlog::info("pinned to CPU {}", o.cpu);
    } else {
      g.cpu_error = std::strerror(rc);
      spdlog::warn("CPU affinity {} refused ({})", o.cpu, g.cpu_error);
    }
  }
  return g;
}

namespace {
ResourceUsage usage(int who) {
  rusage r{};
  getrusage(who, &r);
  return {r.ru_minflt, r.ru_majflt, r.ru_nivcsw, r.ru_nvcsw};
}
}  // namespace

ResourceUsage ResourceUsage::process() {
  return usage(RUSAGE_SELF);
}
ResourceUsage ResourceUsage::thread() {
  return usage(RUSAGE_THREAD);
}

nlohmann::json to_json(const ResourceUsage& u) {
  return {{"minor_faults", u.minor_faults},
          {"major_faults", u.major_faults},
          {"involuntary_context_switches", u.involuntary_switches},
          {"voluntary_context_switches", u.voluntary_switches}};
}

std::string policy_name(int policy) {
  constexpr std::array<NamedValue<int>, 5> kPolicies{{{SCHED_OTHER, "SCHED_OTHER"},
                                                      {SCHED_FIFO, "SCHED_FIFO"},
                                                      {SCHED_RR, "SCHED_RR"},
                                                      {SCHED_BATCH, "SCHED_BATCH"},
                                                      {SCHED_IDLE, "SCHED_IDLE"}}};
  const std::string_view name = name_of(kPolicies, policy);
  return name.empty() ? "policy " + std::to_string(policy) : std::string(name);
}

nlohmann::json thread_scheduling(const RealtimeGrant& grant) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [tid, name] : dds::process_threads()) {
    sched_param sp{};
    const int policy = sched_getscheduler(tid);
    sched_getparam(tid, &sp);
    nlohmann::json t = {{"name", name}, {"tid", tid}, {"policy", policy_name(policy)}, {"priority", sp.sched_priority}};
    for (const auto& d : grant.dds_threads) {
      if (d.tid == tid) {
        t["asked"] = {{"policy", "SCHED_FIFO"}, {"priority", d.priority_asked}};
        if (!d.granted) {
          t["refused"] = d.error;
        }
      }
    }
    out.push_back(t);
  }
  return out;
}

void RealtimeReport::start(const RealtimeGrant& grant) {
  grant_ = grant;
  process_start_ = ResourceUsage::process();
  thread_start_ = ResourceUsage::thread();
}

void RealtimeReport::stop() {
  process_run_ = ResourceUsage::process() - process_start_;
  thread_run_ = ResourceUsage::thread() - thread_start_;
  stopped_ = true;
}

void RealtimeReport::write(const std::string& path, const std::string& service) const {
  if (path.empty()) {
    return;
  }
  nlohmann::json j;
  j["service"] = service;
  const RealtimeGrant& g = grant_;
  nlohmann::json s;
  s["asked"] = {{"policy", g.priority_asked > 0 ? "SCHED_FIFO" : "SCHED_OTHER"},
                {"priority", g.priority_asked},
                {"cpu", g.cpu_asked >= 0 ? nlohmann::json(g.cpu_asked) : nlohmann::json(nullptr)},
                {"memory_lock", g.memory_lock_asked},
                {"dds_threads", g.dds_priority_asked > 0 ? nlohmann::json{{"policy", "SCHED_FIFO"},
                                                                          {"priority", g.dds_priority_asked},
                                                                          {"names", g.dds_threads_asked}}
                                                         : nlohmann::json(nullptr)}};
  // What the kernel has for the loop's thread at the end of the run (read back, not assumed).
  int policy = 0;
  sched_param sp{};
  pthread_getschedparam(pthread_self(), &policy, &sp);
  cpu_set_t set;
  CPU_ZERO(&set);
  nlohmann::json cpus = nlohmann::json::array();
  if (pthread_getaffinity_np(pthread_self(), sizeof(set), &set) == 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &set)) {
        cpus.push_back(c);
      }
    }
  }
  s["granted"] = {{"policy", policy_name(policy)},
                  {"priority", sp.sched_priority},
                  {"cpus", cpus},
                  {"memory_lock", g.memory_locked}};
  nlohmann::json refused = nlohmann::json::array();
  if (g.priority_asked > 0 && !g.fifo_granted) {
    refused.push_back(fmt::format("SCHED_FIFO {}: {}", g.priority_asked, g.fifo_error));
  }
  if (g.cpu_asked >= 0 && !g.cpu_granted) {
    refused.push_back(fmt::format("CPU {}: {}", g.cpu_asked, g.cpu_error));
  }
  if (g.memory_lock_asked && !g.memory_locked) {
    refused.push_back(fmt::format("mlockall: {}", g.memory_lock_error));
  }
  for (const auto& t : g.dds_threads) {
    if (!t.granted) {
      refused.push_back(fmt::format("Cyclone thread {} SCHED_FIFO {}: {}", t.name, t.priority_asked, t.error));
    }
  }
  s["refused"] = refused;
  s["prefaulted_stack_bytes"] = g.prefaulted_stack_bytes;
  s["prefaulted_heap_bytes"] = g.prefaulted_heap_bytes;
  s["threads"] = thread_scheduling(g);
  j["scheduling"] = s;
  j["resources"] = {{"loop", stopped_ ? to_json(process_run_) : nlohmann::json(nullptr)},
                    {"loop_thread", stopped_ ? to_json(thread_run_) : nlohmann::json(nullptr)},
                    {"before_loop", to_json(process_start_)}};
  nlohmann::json hops = nlohmann::json::object();
  for (const auto& [name, h] : hops_) {
    hops[name] = rt::to_json(*h, /*buckets=*/true);
  }
  j["loop_budget"] = hops;
  j["counts"] = counts_;
  if (own_stalls_ != nullptr) {
    j["own_stalls"] = own_stalls_->json();
  }
  write_json_file(path, j);
}

rt::OwnStallConfig own_stall_config(std::int64_t period_ns) {
  rt::OwnStallConfig c;
  c.period_ns = period_ns;
  c.min_gap_ns = 10 * period_ns;
  c.caught_up_late_ns = 2 * period_ns;
  c.max_catch_up_ns = 50 * period_ns;
  c.grace_ns = 20 * period_ns;
  return c;
}

int64_t PeriodicTimer::sleep_until_tick(std::uint64_t k) const {
  const int64_t due = due_ns(k);
  timespec ts{};
  ts.tv_sec = due / 1'000'000'000;
  ts.tv_nsec = due % 1'000'000'000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  return now_ns() - due;
}

}  // namespace ev4wd::svc

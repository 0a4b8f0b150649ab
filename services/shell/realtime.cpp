#include "shell/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <numeric>

#include "shell/shell.hpp"

namespace ev4wd::svc {

void apply_realtime(const ServiceOptions& o) {
  if (o.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = o.rt_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
      spdlog::info("SCHED_FIFO priority {} granted", o.rt_priority);
    } else {
      spdlog::warn("SCHED_FIFO priority {} refused ({}): running with normal scheduling", o.rt_priority,
                   std::strerror(rc));
    }
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(o.cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc == 0) {
      spdlog::info("pinned to CPU {}", o.cpu);
    } else {
      spdlog::warn("CPU affinity {} refused ({})", o.cpu, std::strerror(rc));
    }
  }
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

LatencyStats::Summary LatencyStats::summary() const {
  Summary s;
  s.n = count_;
  if (samples_.empty()) {
    return s;
  }
  std::vector<double> v = samples_;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
    return v[std::min(i, v.size() - 1)];
  };
  s.p50 = at(0.5);
  s.p99 = at(0.99);
  s.p999 = at(0.999);
  s.max = v.back();
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}

}  // namespace ev4wd::svc

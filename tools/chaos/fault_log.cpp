#include "fault_log.hpp"

#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <stdexcept>

#include "runtime/shell.hpp"

namespace ev4wd::chaos {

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

FaultLog::FaultLog(const std::string& path) : f_(path, std::ios::trunc) {
  if (!f_) {
    throw std::runtime_error(path + ": cannot write the fault log");
  }
}

void FaultLog::write(nlohmann::json e, int64_t mono, int64_t epoch_ns, double dt_s) {
  e["seq"] = seq_++;
  e["wall_time"] = iso_time(wall_ns() - (svc::now_ns() - mono));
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

}  // namespace ev4wd::chaos

// ev4wd-chaos report, its metrics: what each fault did (detected, how fast, its effect on the vehicle) and the
// campaign's totals, computed from the records (report_records.hpp) into the report's JSON (docs/faults.md). No
// file is read or written here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "report.hpp"
#include "report_records.hpp"

namespace ev4wd::chaos {

/// ISO 26262's fault tolerant time interval of a torque fault on a vehicle: of the order of 100 ms (docs/faults.md).
inline constexpr double kFttiMs = 100.0;
/// A stop of another service: an exclusion of a wheel up to this long after SIGCONT is the stop's (the consumer's
/// own-stall grace is 20 periods after it caught up).
inline constexpr double kStopJudgedMs = 200.0;
/// The wheels' command timeout as ev4wd-chaos starts them (ev4wd-wheel --command-timeout, its default).
inline constexpr double kCommandTimeoutPeriods = 5.0;

/// The wheels' command timeout at control period `dt_s`, ms.
[[nodiscard]] double command_timeout_ms(double dt_s);

/// The trace columns the report reads; `ok` when every one is there and the trace has rows.
struct TraceView {
  const std::vector<double>* t = nullptr;
  const std::vector<double>* yaw_rate = nullptr;
  const std::vector<double>* yaw_rate_ref = nullptr;
  const std::vector<double>* vx = nullptr;
  const std::vector<double>* vx_ref = nullptr;
  const std::vector<double>* fx_unallocated = nullptr;
  const std::vector<double>* mz_unallocated = nullptr;
  const std::vector<double>* x = nullptr;
  const std::vector<double>* y = nullptr;
  const std::optional<LanePath>* path = nullptr;  ///< lateral deviation = y - path(x); none: not computed
  bool ok = false;
};
[[nodiscard]] TraceView view_trace(const Trace& trace, const std::optional<LanePath>& path);

/// Over a window of run time: the largest absolute errors and unallocated demand, and the means of some (NaN where
/// the window holds no row, or the trace is not ok).
struct Peaks {
  double yaw_err = std::numeric_limits<double>::quiet_NaN();  ///< |r - r_ref|, rad/s
  double speed_err_kmh = std::numeric_limits<double>::quiet_NaN();
  double fx_un = std::numeric_limits<double>::quiet_NaN();    ///< N
  double mz_un = std::numeric_limits<double>::quiet_NaN();    ///< N m
  double lat_dev = std::numeric_limits<double>::quiet_NaN();  ///< m (needs the path)
  double fx_un_mean = std::numeric_limits<double>::quiet_NaN();
  double mz_un_mean = std::numeric_limits<double>::quiet_NaN();
  double speed_err_mean_kmh = std::numeric_limits<double>::quiet_NaN();
};
/// The rows with t0_s <= t_s < t1_s.
[[nodiscard]] Peaks peaks(const TraceView& trace, double t0_s, double t1_s);

/// The fault log's events, with the queries the judgements make.
class FaultEvents {
 public:
  explicit FaultEvents(const std::vector<nlohmann::json>& events);
  [[nodiscard]] const std::vector<nlohmann::json>& all() const { return events_; }
  /// The faults sent (event "inject"), in log order.
  [[nodiscard]] const std::vector<const nlohmann::json*>& injects() const { return injects_; }
  /// Run time of a CLOCK_MONOTONIC stamp (from the last run_start's epoch), s.
  [[nodiscard]] double run_s(std::int64_t mono_ns) const { return static_cast<double>(mono_ns - epoch_ns_) * 1e-9; }
  /// The stamp of the first event `event` on `target` (in log order) with from <= mono_ns < to; 0 if none.
  [[nodiscard]] std::int64_t first_after(const std::string& event, const std::string& target, std::int64_t from,
                                         std::int64_t to) const;

 private:
  const std::vector<nlohmann::json>& events_;
  std::vector<const nlohmann::json*> injects_;
  std::int64_t epoch_ns_ = 0;
};

/// The allocator's liveliness losses per wheel target ("wheel-fl"), its own stamps (summary.json
/// realtime.allocator_wheels.wheels.W.loss_events).
[[nodiscard]] std::map<std::string, std::vector<std::int64_t>> liveliness_losses(const CampaignRecords& records);

/// The judgement of fault k (the k-th inject): its latencies, its detection and the peaks over its window. Keys as
/// report.json's faults[] (docs/faults.md).
[[nodiscard]] nlohmann::json judge_fault(const CampaignRecords& records, const FaultEvents& events,
                                         const std::map<std::string, std::vector<std::int64_t>>& losses,
                                         const TraceView& trace, std::size_t k, const ReportOptions& options);

/// The report's JSON (report.json without `plots`): the faults judged and the campaign's totals.
[[nodiscard]] nlohmann::json campaign_metrics(const CampaignRecords& records, const ReportOptions& options);

}  // namespace ev4wd::chaos

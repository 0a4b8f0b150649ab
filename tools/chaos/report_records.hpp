// ev4wd-chaos report, its readers: a campaign directory as ev4wd-chaos run wrote it (campaign.json, chaos.json,
// faults.jsonl) and the run's records as the launcher and the recorder wrote them (summary.json, trace.csv), read
// into plain data; nothing here judges a fault (report_metrics.hpp) or writes anything (report_render.hpp).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "report.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd::chaos {

/// trace.csv by column. A row that does not parse as every column's number (a truncated or malformed row: an
/// incomplete record) is counted in bad_rows and left out of every column.
struct Trace {
  std::map<std::string, std::vector<double>> cols;
  std::size_t rows = 0;
  std::size_t bad_rows = 0;
  [[nodiscard]] const std::vector<double>* col(const std::string& n) const {
    auto it = cols.find(n);
    return it == cols.end() ? nullptr : &it->second;
  }
};

/// faults.jsonl: one JSON object per line, in the order written; lines that are not one are counted.
struct FaultLog {
  std::vector<nlohmann::json> events;
  std::size_t bad_lines = 0;
};

/// Everything the report reads.
struct CampaignRecords {
  nlohmann::json campaign;  ///< campaign.json
  nlohmann::json chaos;     ///< chaos.json
  FaultLog log;             ///< faults.jsonl
  std::string run_dir;      ///< the launcher's --out
  bool have_summary = false;
  nlohmann::json summary;  ///< run_dir/summary.json (null without it)
  Trace trace;             ///< run_dir/trace.csv (empty without it)
  double dt_s = 1e-3;      ///< control period (chaos.json)
  /// The scenario's path (lateral deviation); none when the scenario has none or cannot be loaded.
  std::optional<LanePath> path;
};

/// The JSON in `path`. Throws std::runtime_error naming the file if it is missing or not JSON.
nlohmann::json read_json(const std::string& path);

/// trace.csv; empty (no columns) if the file is missing.
Trace read_trace(const std::string& path);

/// faults.jsonl. Throws std::runtime_error naming the file if it is missing.
FaultLog read_fault_log(const std::string& path);

/// The records of campaign directory `dir` (the run's directory: options.run_dir, else chaos.json's run_dir, else
/// dir/run). Throws std::runtime_error naming the file if campaign.json, chaos.json or faults.jsonl is missing or
/// unreadable; summary.json and trace.csv may be missing (an incomplete record, reported as such).
CampaignRecords read_records(const std::string& dir, const ReportOptions& options);

}  // namespace ev4wd::chaos

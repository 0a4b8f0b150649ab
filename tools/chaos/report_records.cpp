#include "report_records.hpp"

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "runtime/options.hpp"

namespace ev4wd::chaos {

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) {
    throw std::runtime_error(path + ": missing");
  }
  nlohmann::json j;
  try {
    f >> j;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  return j;
}

Trace read_trace(const std::string& path) {
  Trace t;
  std::ifstream f(path);
  if (!f) {
    return t;
  }
  std::string line;
  std::vector<std::string> names;
  if (std::getline(f, line)) {
    std::stringstream ss(line);
    for (std::string n; std::getline(ss, n, ',');) {
      names.push_back(n);
    }
  }
  std::vector<std::vector<double>*> dst;
  for (const auto& n : names) {
    dst.push_back(&t.cols[n]);
  }
  std::vector<double> row(names.size());
  while (std::getline(f, line)) {
    std::size_t i = 0;
    const char* p = line.c_str();
    char* end = nullptr;
    for (; i < names.size(); ++i) {
      row[i] = std::strtod(p, &end);
      if (end == p) {
        break;
      }
      p = *end == ',' ? end + 1 : end;
    }
    if (i != names.size()) {
      ++t.bad_rows;  // a truncated or malformed row (an incomplete record)
      continue;
    }
    for (i = 0; i < names.size(); ++i) {
      dst[i]->push_back(row[i]);
    }
    ++t.rows;
  }
  return t;
}

FaultLog read_fault_log(const std::string& path) {
  FaultLog log;
  std::ifstream f(path);
  if (!f) {
    throw std::runtime_error(path + ": missing");
  }
  for (std::string line; std::getline(f, line);) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      ++log.bad_lines;
    } else {
      log.events.push_back(std::move(j));
    }
  }
  return log;
}

CampaignRecords read_records(const std::string& dir, const ReportOptions& options) {
  CampaignRecords r;
  r.campaign = read_json(dir + "/campaign.json");
  r.chaos = read_json(dir + "/chaos.json");
  r.log = read_fault_log(dir + "/faults.jsonl");
  r.run_dir = !options.run_dir.empty()         ? options.run_dir
              : r.chaos["run_dir"].is_string() ? r.chaos["run_dir"].get<std::string>()
                                               : dir + "/run";
  r.have_summary = std::filesystem::exists(r.run_dir + "/summary.json");
  if (r.have_summary) {
    r.summary = read_json(r.run_dir + "/summary.json");
  }
  r.trace = read_trace(r.run_dir + "/trace.csv");
  r.dt_s = r.chaos.value("dt_s", 1e-3);
  try {
    svc::ServiceOptions so;
    so.scenario = r.campaign["system"]["scenario"].get<std::string>();
    so.strategy = r.campaign["system"]["strategy"].get<std::string>();
    r.path = svc::make_sim_config(so).maneuver.path;
  } catch (const std::exception&) {
    r.path.reset();
  }
  return r;
}

}  // namespace ev4wd::chaos

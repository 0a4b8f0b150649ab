// The per-step trace: CSV (always) and MATLAB .mat (on request, through matio), same columns in both.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "sim/record.hpp"

namespace ev4wd {

/// Column names of the trace, in order (units in the names).
const std::vector<std::string>& trace_columns();

/// Fill `row` (size trace_columns().size()) from a record. No allocation when row has the right size.
void trace_row(const StepRecord& r, std::vector<double>& row);

class TraceWriter {
 public:
  /// Writes CSV to csv_path; if mat_path is non-empty, also collects the columns and writes a .mat at close().
  /// `every` keeps one step in `every` (1 = all). Throws std::runtime_error if a file cannot be opened.
  TraceWriter(const std::string& csv_path, const std::string& mat_path, int every);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  void add(const StepRecord& r);
  /// Flush and write the .mat. Throws std::runtime_error on failure.
  void close();

 private:
  std::FILE* csv_ = nullptr;
  std::string csv_path_;
  std::string mat_path_;
  int every_;
  std::vector<double> row_;
  std::vector<std::vector<double>> columns_;
  std::string line_;
};

}  // namespace ev4wd

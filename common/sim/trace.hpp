// The per-step trace: CSV (always) and MATLAB .mat (on request, through matio), same columns in both.
//
// The CSV holds whole rows only, also when the writing process is killed (SIGKILL) at any instant: the kernel
// cuts a write(2) interrupted by a fatal signal at a page boundary of the file, never elsewhere, so the writer keeps
// every page boundary at a row boundary. A row that would straddle one is preceded by padding written into the row
// before it as trailing zeros of its numbers ("0.5" -> "0.5000", "3" -> "3.00", "1e-09" -> "1.00e-09": the same
// values), and rows are written in whole pages (when kFlushBytes are buffered, on flush()), the last partial page at
// close(). A killed writer loses the rows still buffered (at most kFlushBytes) and leaves a file ending in '\n'.
#pragma once

#include <cstddef>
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
  /// Buffered CSV bytes that trigger a write (about a dozen rows).
  static constexpr std::size_t kFlushBytes = 16 * 1024;

  /// Writes CSV to csv_path; if mat_path is non-empty, also collects the columns and writes a .mat at close().
  /// `every` keeps one step in `every` (1 = all). Throws std::runtime_error if a file cannot be opened.
  TraceWriter(const std::string& csv_path, const std::string& mat_path, int every);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  void add(const StepRecord& r);
  /// Writes the buffered whole pages (the rows of a last partial page stay buffered until it fills or close()).
  /// Throws std::runtime_error on failure.
  void flush();
  /// Flush and write the .mat. Throws std::runtime_error on failure.
  void close();

 private:
  void write_bytes(std::size_t n);  ///< the first n buffered bytes
  void pad_last_row(std::size_t bytes);

  int csv_fd_ = -1;
  std::string csv_path_;
  std::string mat_path_;
  int every_;
  std::vector<double> row_;
  std::vector<std::vector<double>> columns_;
  std::string line_;
  std::string buffer_;  ///< rows not yet written; starts at file offset written_
  std::uint64_t written_ = 0;
  std::uint64_t last_row_offset_ = ~0ULL;  ///< file offset of the last data row (paddable), none yet: ~0
  std::size_t page_ = 4096;
};

}  // namespace ev4wd

// QP dump for offline replay (docs/qp-solver.md, "QP dump format"): QpRecorder appends solved QPs to a text file,
// QpReader reads them back one record at a time. File I/O and allocation: a debugging aid, not for the 1 kHz loop.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "solver/qp_types.hpp"

namespace ev4wd::qp {

/// One dumped QP: the data, the warm start that was given, and what our solver returned.
struct QpRecord {
  Problem problem;
  bool has_warm_x = false;
  Eigen::VectorXd warm_x;                ///< size n when has_warm_x
  std::vector<ActiveState> warm_bounds;  ///< empty when no active-set warm start was given
  std::vector<ActiveState> warm_rows;
  Solution solution;
  Status status = Status::kSolved;
  int iterations = 0;
  double objective = 0.0;

  /// The warm start as it was passed to solve() (views into this record).
  [[nodiscard]] WarmStart warm_start() const;
};

class QpRecorder {
 public:
  /// Opens (creating or appending to) the dump file. Check ok().
  explicit QpRecorder(const std::string& path);
  ~QpRecorder();
  QpRecorder(const QpRecorder&) = delete;
  QpRecorder& operator=(const QpRecorder&) = delete;

  [[nodiscard]] bool ok() const { return file_ != nullptr; }
  [[nodiscard]] int records_written() const { return count_; }

  /// Appends one record and flushes. Returns false on an I/O error.
  bool record(const Problem& problem, const WarmStart& warm_start, const Solution& solution, const Info& info);

 private:
  std::FILE* file_ = nullptr;
  int count_ = 0;
};

class QpReader {
 public:
  explicit QpReader(const std::string& path);
  ~QpReader();
  QpReader(const QpReader&) = delete;
  QpReader& operator=(const QpReader&) = delete;

  [[nodiscard]] bool ok() const { return file_ != nullptr && error_.empty(); }
  /// Reads the next record; false at the end of the file or on a format error (then error() is not empty).
  bool next(QpRecord* record);
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  bool token(std::string* out);
  bool expect(const char* keyword);
  bool number(double* out);
  bool integer(long* out);
  bool vector(Eigen::VectorXd* v, Eigen::Index size);
  bool states(std::vector<ActiveState>* s, Eigen::Index size);

  std::FILE* file_ = nullptr;
  std::string error_;
};

}  // namespace ev4wd::qp

#include "solver/qp_recorder.hpp"

#include <cerrno>
#include <cstdlib>

namespace ev4wd::qp {

namespace {

void write_row(std::FILE* f, const char* key, const Eigen::VectorXd& v) {
  std::fprintf(f, "%s", key);
  for (Eigen::Index i = 0; i < v.size(); ++i) std::fprintf(f, " %.17g", v(i));
  std::fprintf(f, "\n");
}

void write_states(std::FILE* f, const std::vector<ActiveState>& s) {
  for (ActiveState a : s) std::fprintf(f, " %d", static_cast<int>(a));
}

}  // namespace

WarmStart QpRecord::warm_start() const {
  WarmStart w;
  if (has_warm_x) w.x = &warm_x;
  w.bounds = warm_bounds;
  w.rows = warm_rows;
  return w;
}

QpRecorder::QpRecorder(const std::string& path) : file_(std::fopen(path.c_str(), "a")) {}

QpRecorder::~QpRecorder() {
  if (file_ != nullptr) std::fclose(file_);
}

bool QpRecorder::record(const Problem& p, const WarmStart& w, const Solution& s, const Info& info) {
  if (file_ == nullptr) return false;
  const Eigen::Index n = p.h.rows();
  const Eigen::Index m = p.a.rows();
  std::fprintf(file_, "qp n %td m %td\n", n, m);
  std::fprintf(file_, "H\n");
  for (Eigen::Index r = 0; r < n; ++r) {
    for (Eigen::Index c = 0; c < n; ++c) std::fprintf(file_, c == 0 ? "%.17g" : " %.17g", p.h(r, c));
    std::fprintf(file_, "\n");
  }
  write_row(file_, "f", p.f);
  std::fprintf(file_, "A\n");
  for (Eigen::Index r = 0; r < m; ++r) {
    for (Eigen::Index c = 0; c < n; ++c) std::fprintf(file_, c == 0 ? "%.17g" : " %.17g", p.a(r, c));
    std::fprintf(file_, "\n");
  }
  write_row(file_, "l", p.l);
  write_row(file_, "u", p.u);
  write_row(file_, "lb", p.lb);
  write_row(file_, "ub", p.ub);
  if (w.x != nullptr) {
    write_row(file_, "warm_x 1", *w.x);
  } else {
    std::fprintf(file_, "warm_x 0\n");
  }
  const bool has_active = !w.bounds.empty() || !w.rows.empty();
  std::fprintf(file_, "warm_active %d", has_active ? 1 : 0);
  if (has_active) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      std::fprintf(file_, " %d", w.bounds.empty() ? 0 : static_cast<int>(w.bounds[uk]));
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      std::fprintf(file_, " %d", w.rows.empty() ? 0 : static_cast<int>(w.rows[ui]));
    }
  }
  std::fprintf(file_, "\n");
  const std::string status(to_string(info.status));
  std::fprintf(file_, "status %s iterations %d objective %.17g\n", status.c_str(), info.iterations, info.objective);
  write_row(file_, "x", s.x);
  write_row(file_, "y", s.y);
  write_row(file_, "z", s.z);
  std::fprintf(file_, "active");
  write_states(file_, s.bound_state);
  write_states(file_, s.row_state);
  std::fprintf(file_, "\nend\n");
  ++count_;
  return std::fflush(file_) == 0;
}

QpReader::QpReader(const std::string& path) : file_(std::fopen(path.c_str(), "r")) {
  if (file_ == nullptr) error_ = "cannot open " + path;
}

QpReader::~QpReader() {
  if (file_ != nullptr) std::fclose(file_);
}

bool QpReader::token(std::string* out) {
  out->clear();
  int c = std::fgetc(file_);
  while (c == ' ' || c == '\n' || c == '\t' || c == '\r') c = std::fgetc(file_);
  while (c != EOF && c != ' ' && c != '\n' && c != '\t' && c != '\r') {
    out->push_back(static_cast<char>(c));
    c = std::fgetc(file_);
  }
  return !out->empty();
}

bool QpReader::expect(const char* keyword) {
  std::string t;
  if (!token(&t) || t != keyword) {
    error_ = std::string("expected '") + keyword + "', got '" + t + "'";
    return false;
  }
  return true;
}

bool QpReader::number(double* out) {
  std::string t;
  if (!token(&t)) {
    error_ = "unexpected end of file";
    return false;
  }
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0') {
    error_ = "bad number '" + t + "'";
    return false;
  }
  return true;
}

bool QpReader::integer(long* out) {
  double v = 0.0;
  if (!number(&v)) return false;
  *out = static_cast<long>(v);
  return true;
}

bool QpReader::vector(Eigen::VectorXd* v, Eigen::Index size) {
  v->resize(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    if (!number(&(*v)(i))) return false;
  }
  return true;
}

bool QpReader::states(std::vector<ActiveState>* s, Eigen::Index size) {
  s->assign(static_cast<std::size_t>(size), ActiveState::kInactive);
  for (auto& a : *s) {
    long v = 0;
    if (!integer(&v)) return false;
    if (v < 0 || v > 3) {
      error_ = "bad active state";
      return false;
    }
    a = static_cast<ActiveState>(v);
  }
  return true;
}

bool QpReader::next(QpRecord* rec) {
  if (!ok()) return false;
  std::string t;
  if (!token(&t)) return false;  // clean end of file
  if (t != "qp") {
    error_ = "expected 'qp', got '" + t + "'";
    return false;
  }
  long n = 0;
  long m = 0;
  if (!expect("n") || !integer(&n) || !expect("m") || !integer(&m)) return false;
  if (n < 1 || m < 0) {
    error_ = "bad dimensions";
    return false;
  }
  Problem& p = rec->problem;
  p.h.resize(n, n);
  p.a.resize(m, n);
  if (!expect("H")) return false;
  for (long r = 0; r < n; ++r) {
    for (long c = 0; c < n; ++c) {
      if (!number(&p.h(r, c))) return false;
    }
  }
  if (!expect("f") || !vector(&p.f, n) || !expect("A")) return false;
  for (long r = 0; r < m; ++r) {
    for (long c = 0; c < n; ++c) {
      if (!number(&p.a(r, c))) return false;
    }
  }
  if (!expect("l") || !vector(&p.l, m) || !expect("u") || !vector(&p.u, m) || !expect("lb") || !vector(&p.lb, n) ||
      !expect("ub") || !vector(&p.ub, n)) {
    return false;
  }
  long flag = 0;
  if (!expect("warm_x") || !integer(&flag)) return false;
  rec->has_warm_x = flag != 0;
  rec->warm_x.resize(0);
  if (rec->has_warm_x && !vector(&rec->warm_x, n)) return false;
  if (!expect("warm_active") || !integer(&flag)) return false;
  rec->warm_bounds.clear();
  rec->warm_rows.clear();
  if (flag != 0 && (!states(&rec->warm_bounds, n) || !states(&rec->warm_rows, m))) return false;
  long iterations = 0;
  if (!expect("status") || !token(&t)) return false;
  if (!status_from_string(t, &rec->status)) {
    error_ = "bad status '" + t + "'";
    return false;
  }
  if (!expect("iterations") || !integer(&iterations) || !expect("objective") || !number(&rec->objective)) return false;
  rec->iterations = static_cast<int>(iterations);
  Solution& s = rec->solution;
  if (!expect("x") || !vector(&s.x, n) || !expect("y") || !vector(&s.y, m) || !expect("z") || !vector(&s.z, n) ||
      !expect("active") || !states(&s.bound_state, n) || !states(&s.row_state, m) || !expect("end")) {
    return false;
  }
  return true;
}

}  // namespace ev4wd::qp

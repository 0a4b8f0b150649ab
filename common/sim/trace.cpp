#include "sim/trace.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <matio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iterator>
#include <stdexcept>

namespace ev4wd {

const std::vector<std::string>& trace_columns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c{"t_s",
                               "x_m",
                               "y_m",
                               "yaw_rad",
                               "vx_m_s",
                               "vy_m_s",
                               "yaw_rate_rad_s",
                               "vx_ref_m_s",
                               "yaw_rate_ref_rad_s",
                               "steer_rad",
                               "fx_demand_n",
                               "mz_demand_nm",
                               "fx_unallocated_n",
                               "mz_unallocated_nm",
                               "alloc_status",
                               "solve_time_us",
                               "iterations",
                               "wheels_allocated"};
    for (const char* q : {"torque_planned_nm", "torque_nm", "omega_rad_s", "i_d_a", "i_q_a", "u_d_v", "u_q_v", "p_in_w",
                          "fz_n", "fx_n", "fy_n", "kappa", "alpha_rad", "health"}) {
      for (const auto& w : kWheelNames) {
        c.push_back(std::string(q) + "_" + std::string(w));
      }
    }
    for (const char* e : {"e_in_j", "e_copper_j", "e_series_j", "e_iron_j", "e_slip_long_j", "e_slip_lat_j", "e_drag_j",
                          "e_rolling_j"}) {
      c.emplace_back(e);
    }
    return c;
  }();
  return cols;
}

void trace_row(const StepRecord& r, std::vector<double>& row) {
  row.resize(trace_columns().size());
  std::size_t i = 0;
  for (double v : {r.t_s, r.x_m, r.y_m, r.yaw_rad, r.vx_m_s, r.vy_m_s, r.yaw_rate_rad_s, r.vx_ref_m_s,
                   r.yaw_rate_ref_rad_s, r.steer_rad, r.fx_demand_n, r.mz_demand_nm, r.fx_unallocated_n,
                   r.mz_unallocated_nm, static_cast<double>(r.alloc_status), r.solve_time_us,
                   static_cast<double>(r.iterations), static_cast<double>(r.wheels_allocated)}) {
    row[i++] = v;
  }
  for (const PerWheel<double>* q : {&r.torque_planned_nm, &r.torque_nm, &r.omega_rad_s, &r.i_d_a, &r.i_q_a, &r.u_d_v,
                                    &r.u_q_v, &r.p_in_w, &r.fz_n, &r.fx_n, &r.fy_n, &r.kappa, &r.alpha_rad}) {
    for (double v : *q) {
      row[i++] = v;
    }
  }
  for (std::uint32_t h : r.wheel_health) {
    row[i++] = static_cast<double>(h);
  }
  for (double v :
       {r.e_in_j, r.e_copper_j, r.e_series_j, r.e_iron_j, r.e_slip_long_j, r.e_slip_lat_j, r.e_drag_j, r.e_rolling_j}) {
    row[i++] = v;
  }
}

TraceWriter::TraceWriter(const std::string& csv_path, const std::string& mat_path, int every)
    : csv_path_(csv_path), mat_path_(mat_path), every_(every < 1 ? 1 : every) {
  const long page = ::sysconf(_SC_PAGESIZE);
  page_ = page > 0 ? static_cast<std::size_t>(page) : 4096;
  csv_fd_ = ::open(csv_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (csv_fd_ < 0) {
    throw std::runtime_error(csv_path + ": cannot open trace for writing: " + std::strerror(errno));
  }
  buffer_.reserve(kFlushBytes + 2 * page_);
  for (const auto& c : trace_columns()) {
    buffer_ += (buffer_.empty() ? "" : ",") + c;
  }
  buffer_ += '\n';
  if (!mat_path_.empty()) {
    columns_.resize(trace_columns().size());
  }
  row_.resize(trace_columns().size());
}

TraceWriter::~TraceWriter() {
  if (csv_fd_ >= 0) {
    try {
      write_bytes(buffer_.size());
    } catch (const std::exception&) {  // a destructor does not throw; close() reports write errors
    }
    ::close(csv_fd_);
  }
}

void TraceWriter::add(const StepRecord& r) {
  if (r.step % static_cast<std::uint64_t>(every_) != 0) {
    return;
  }
  trace_row(r, row_);
  line_.clear();
  auto out = std::back_inserter(line_);
  for (std::size_t i = 0; i < row_.size(); ++i) {
    fmt::format_to(out, "{}{:.9g}", i == 0 ? "" : ",", row_[i]);
  }
  line_ += '\n';
  const std::uint64_t offset = written_ + buffer_.size();
  const std::size_t in_page = static_cast<std::size_t>(offset % page_);
  if (in_page != 0 && in_page + line_.size() > page_ && line_.size() <= page_) {
    pad_last_row(page_ - in_page);  // this row then starts on the page boundary
  }
  last_row_offset_ = written_ + buffer_.size();
  buffer_ += line_;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    columns_[i].push_back(row_[i]);
  }
  if (buffer_.size() >= kFlushBytes) {
    flush();
  }
}

void TraceWriter::pad_last_row(std::size_t bytes) {
  if (last_row_offset_ == ~0ULL || last_row_offset_ < written_) {
    return;  // no data row before this one (the header), or already written: cannot happen with rows < a page
  }
  const std::size_t start = static_cast<std::size_t>(last_row_offset_ - written_);
  // The fields of the last row (without its '\n'), each finite number able to take trailing zeros.
  std::vector<std::string> fields;
  std::string field;
  for (std::size_t i = start; i + 1 < buffer_.size(); ++i) {
    if (buffer_[i] == ',') {
      fields.push_back(field);
      field.clear();
    } else {
      field += buffer_[i];
    }
  }
  fields.push_back(field);
  const auto paddable = [](const std::string& f) {
    return !f.empty() && f.find_first_of("ni") == std::string::npos;  // not nan, inf
  };
  std::size_t left = bytes;
  bool any = true;
  while (left > 0 && any) {
    any = false;
    for (std::string& f : fields) {
      if (left == 0) {
        break;
      }
      if (!paddable(f)) {
        continue;
      }
      any = true;
      const std::size_t e = f.find('e');
      const std::size_t end = e == std::string::npos ? f.size() : e;
      const bool has_point = f.find('.') < end;
      f.insert(end, 1, has_point ? '0' : '.');
      --left;
    }
  }
  buffer_.resize(start);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    buffer_ += (i == 0 ? "" : ",") + fields[i];
  }
  buffer_ += '\n';
}

void TraceWriter::write_bytes(std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(csv_fd_, buffer_.data() + done, n - done);
    if (w < 0 && errno == EINTR) {
      continue;
    }
    if (w <= 0) {
      throw std::runtime_error(csv_path_ + ": write failed: " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(w);
  }
  buffer_.erase(0, n);
  written_ += n;
}

void TraceWriter::flush() {
  if (csv_fd_ >= 0) {
    write_bytes(buffer_.size() - static_cast<std::size_t>((written_ + buffer_.size()) % page_));
  }
}

void TraceWriter::close() {
  if (csv_fd_ >= 0) {
    std::string error;
    try {
      write_bytes(buffer_.size());  // the last partial page: less than a page from a page boundary, one piece
    } catch (const std::exception& e) {
      error = e.what();
    }
    if (::close(csv_fd_) != 0 && error.empty()) {
      error = csv_path_ + ": close failed: " + std::strerror(errno);
    }
    csv_fd_ = -1;
    if (!error.empty()) {
      throw std::runtime_error(error);
    }
  }
  if (mat_path_.empty()) {
    return;
  }
  mat_t* mat = Mat_CreateVer(mat_path_.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) {
    throw std::runtime_error(mat_path_ + ": cannot create MAT file");
  }
  const auto& names = trace_columns();
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::size_t dims[2] = {columns_[i].size(), 1};
    matvar_t* v = Mat_VarCreate(names[i].c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, columns_[i].data(), 0);
    if (v == nullptr || Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE) != 0) {
      if (v != nullptr) {
        Mat_VarFree(v);
      }
      Mat_Close(mat);
      throw std::runtime_error(mat_path_ + ": cannot write variable " + names[i]);
    }
    Mat_VarFree(v);
  }
  Mat_Close(mat);
}

}  // namespace ev4wd

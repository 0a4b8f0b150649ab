// Drive cycles from CSV (time_s, a speed, at most one steering-wheel angle), and a window of a cycle.
#include "scenario/maneuver.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace ev4wd {

namespace {

/// The columns a drive-cycle CSV may have: time_s, one speed and at most one steering-wheel angle.
constexpr const char* kCsvColumns = "time_s, speed_kmh, speed_m_s, steering_wheel_rad, steering_wheel_deg";

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  return out;
}

}  // namespace

Maneuver parse_drive_cycle_csv(std::string_view text, std::string_view source) {
  const std::string src(source);
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  std::vector<std::string> header;
  int col_t = -1;
  int col_v = -1;
  int col_s = -1;
  double v_scale = 1.0;
  double s_scale = 1.0;
  std::vector<double> t;
  std::vector<double> v;
  std::vector<double> s;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(src + ":" + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') {
      continue;
    }
    std::vector<std::string> cells = split_csv_line(line);
    if (line.find_last_not_of(" \t\r") == line.find_last_of(',')) {
      cells.emplace_back();  // a trailing comma: an empty last field (getline drops it)
    }
    if (header.empty()) {
      header = cells;
      // Every column must be one we read: a misspelt one would otherwise be ignored (a cycle run straight).
      auto take = [&](int& col, std::size_t i, const char* quantity) {
        if (col >= 0) {
          fail("columns " + header[static_cast<std::size_t>(col)] + " and " + header[i] + " both give the " + quantity);
        }
        col = static_cast<int>(i);
      };
      for (std::size_t i = 0; i < header.size(); ++i) {
        const std::string& h = header[i];
        if (h == "time_s") {
          take(col_t, i, "time");
        } else if (h == "speed_kmh") {
          take(col_v, i, "speed");
          v_scale = 1.0 / 3.6;
        } else if (h == "speed_m_s") {
          take(col_v, i, "speed");
        } else if (h == "steering_wheel_rad") {
          take(col_s, i, "steering-wheel angle");
        } else if (h == "steering_wheel_deg") {
          take(col_s, i, "steering-wheel angle");
          s_scale = kPi / 180.0;
        } else {
          fail("unknown column '" + h + "' (accepted: " + kCsvColumns + ")");
        }
      }
      if (col_t < 0) {
        fail(std::string("missing column time_s (accepted: ") + kCsvColumns + ")");
      }
      if (col_v < 0) {
        fail("missing column speed_kmh or speed_m_s");
      }
      continue;
    }
    if (cells.size() != header.size()) {
      fail("expected " + std::to_string(header.size()) + " fields, found " + std::to_string(cells.size()));
    }
    auto number = [&](int col, const char* field) {
      const std::string& cell = cells[static_cast<std::size_t>(col)];
      std::size_t used = 0;
      double x = 0.0;
      try {
        x = std::stod(cell, &used);
      } catch (const std::exception&) {
        fail(std::string("field ") + field + ": not a number: '" + cell + "'");
      }
      if (used != cell.size()) {
        fail(std::string("field ") + field + ": not a number: '" + cell + "'");
      }
      if (!std::isfinite(x)) {
        fail(std::string("field ") + field + ": not finite: '" + cell + "'");
      }
      return x;
    };
    const double ti = number(col_t, "time_s");
    const double vi = number(col_v, header[static_cast<std::size_t>(col_v)].c_str()) * v_scale;
    if (!t.empty() && !(ti > t.back())) {
      fail("time_s not strictly increasing (" + cells[static_cast<std::size_t>(col_t)] + " after " +
           std::to_string(t.back()) + ")");
    }
    if (vi < 0.0) {
      fail("speed must be >= 0");
    }
    t.push_back(ti);
    v.push_back(vi);
    if (col_s >= 0) {
      s.push_back(number(col_s, header[static_cast<std::size_t>(col_s)].c_str()) * s_scale);
    }
  }
  if (header.empty()) {
    throw std::runtime_error(
        src + ": no header line (a drive cycle starts with one naming its columns: " + kCsvColumns + ")");
  }
  if (t.size() < 2) {
    throw std::runtime_error(src + ": a drive cycle needs at least two samples, found " + std::to_string(t.size()));
  }
  if (t.front() != 0.0) {
    throw std::runtime_error(src + ": the first sample must be at time_s = 0");
  }
  Maneuver m;
  m.name = src;
  m.description = "drive cycle from " + src;
  m.default_vehicle = "vehicle-a";
  m.duration_s = t.back();
  m.initial_speed_m_s = v.front();
  m.speed_m_s = PiecewiseLinear(t, v);
  if (col_s >= 0) {
    m.steering_wheel_rad = PiecewiseLinear(t, s);
  }
  return m;
}

Maneuver drive_cycle_window(const Maneuver& cycle, double t0_s, double t1_s) {
  std::vector<double> t;
  std::vector<double> v;
  for (std::size_t i = 0; i < cycle.speed_m_s.xs().size(); ++i) {
    const double x = cycle.speed_m_s.xs()[i];
    if (x >= t0_s && x <= t1_s) {
      t.push_back(x - t0_s);
      v.push_back(cycle.speed_m_s.ys()[i]);
    }
  }
  if (t.size() < 2) {
    throw std::invalid_argument(cycle.name + ": fewer than two breakpoints in " + std::to_string(t0_s) + " .. " +
                                std::to_string(t1_s) + " s");
  }
  Maneuver m = cycle;
  m.name = cycle.name + "@" + std::to_string(t0_s) + "-" + std::to_string(t1_s);
  m.speed_m_s = PiecewiseLinear(t, v);
  m.duration_s = t.back();
  m.initial_speed_m_s = v.front();
  return m;
}

}  // namespace ev4wd

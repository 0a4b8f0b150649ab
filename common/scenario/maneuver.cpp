#include "scenario/maneuver.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "core/types.hpp"

namespace ev4wd {

PiecewiseLinear::PiecewiseLinear(std::vector<double> x, std::vector<double> y) : x_(std::move(x)), y_(std::move(y)) {
  if (x_.size() != y_.size() || x_.empty()) {
    throw std::invalid_argument("piecewise-linear profile needs equally many x and y values, at least one");
  }
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (!std::isfinite(x_[i]) || !std::isfinite(y_[i])) {
      throw std::invalid_argument("piecewise-linear profile: non-finite value at breakpoint " + std::to_string(i));
    }
    if (i > 0 && !(x_[i] > x_[i - 1])) {
      throw std::invalid_argument("piecewise-linear profile: x not strictly increasing at breakpoint " +
                                  std::to_string(i));
    }
  }
}

std::size_t PiecewiseLinear::segment(double x) const {
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  const auto i = static_cast<std::size_t>(it - x_.begin());
  return i == 0 ? 0 : i - 1;
}

double PiecewiseLinear::value(double x) const {
  if (x_.empty()) {
    return 0.0;
  }
  if (x <= x_.front()) {
    return y_.front();
  }
  if (x >= x_.back()) {
    return y_.back();
  }
  const std::size_t i = segment(x);
  const double t = (x - x_[i]) / (x_[i + 1] - x_[i]);
  return y_[i] + t * (y_[i + 1] - y_[i]);
}

double PiecewiseLinear::slope(double x) const {
  if (x_.size() < 2 || x < x_.front() || x >= x_.back()) {
    return 0.0;
  }
  const std::size_t i = segment(x);
  return (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
}

double PiecewiseLinear::integral(double x0, double x1) const {
  // Exact for a piecewise-linear function: trapezoids between x0, the breakpoints inside, and x1.
  if (x1 <= x0 || x_.empty()) {
    return 0.0;
  }
  double sum = 0.0;
  double a = x0;
  for (double b : x_) {
    if (b <= a) {
      continue;
    }
    if (b >= x1) {
      break;
    }
    sum += 0.5 * (value(a) + value(b)) * (b - a);
    a = b;
  }
  sum += 0.5 * (value(a) + value(x1)) * (x1 - a);
  return sum;
}

double LanePath::y_m(double x_m) const {
  double y = 0.0;
  for (const LaneTransition& tr : transitions) {
    if (x_m <= tr.x_start_m) {
      return y;
    }
    if (x_m < tr.x_start_m + tr.length_m) {
      return y + 0.5 * (tr.to_offset_m - y) * (1.0 - std::cos(kPi * (x_m - tr.x_start_m) / tr.length_m));
    }
    y = tr.to_offset_m;
  }
  return y;
}

LanePath LanePath::single(double x_start_m, double length_m, double offset_m) {
  LanePath p;
  p.transitions.push_back(LaneTransition{x_start_m, length_m, offset_m});
  return p;
}

void LanePath::validate(const std::string& source) const {
  double end = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    const LaneTransition& tr = transitions[i];
    const std::string where = source + ": path.transitions[" + std::to_string(i) + "]: ";
    if (!std::isfinite(tr.x_start_m) || !std::isfinite(tr.length_m) || !std::isfinite(tr.to_offset_m)) {
      throw std::invalid_argument(where + "values must be finite");
    }
    if (!(tr.length_m > 0.0)) {
      throw std::invalid_argument(where + "length_m must be > 0 (got " + std::to_string(tr.length_m) + ")");
    }
    if (tr.x_start_m < end) {
      throw std::invalid_argument(where + "starts at x_start_m " + std::to_string(tr.x_start_m) +
                                  " before the previous transition ends at " + std::to_string(end));
    }
    end = tr.x_start_m + tr.length_m;
  }
}

Maneuver nedc_maneuver() {
  // ECE-15 breakpoints of the regulation's operation table (reference nedc-ece15.csv; distance 1014.6 m).
  const std::vector<double> t{0,   11,  15,  23,  25,  28,  49,  54,  56,  61,  85,  93,  96,
                              117, 122, 124, 133, 135, 143, 155, 163, 176, 178, 185, 188, 195};
  const std::vector<double> v_kmh{0, 0,  15, 15, 10, 0,  0,  15, 15, 32, 32, 10, 0,
                                  0, 15, 15, 35, 35, 50, 50, 35, 35, 32, 10, 0,  0};
  std::vector<double> v(v_kmh.size());
  std::transform(v_kmh.begin(), v_kmh.end(), v.begin(), [](double k) { return k / 3.6; });
  Maneuver m;
  m.name = "nedc";
  m.description = "NEDC urban cycle (ECE-15), 0-195 s, straight road";
  m.default_vehicle = "vehicle-a";
  m.duration_s = 195.0;
  m.speed_m_s = PiecewiseLinear(t, v);
  return m;
}

namespace {

Maneuver accel_lanechange_decel() {
  // Seed 000 maneuver 1 (its timing is lost in our copy: ours, reference parameters.md): hold 40 km/h for 2 s,
  // accelerate to 50 km/h by 8 s, single lane change of 3.5 m over 3 s at 50 km/h, decelerate to 40 km/h, hold.
  Maneuver m;
  m.name = "accel-lanechange-decel";
  m.description = "seed 000: 40 -> 50 km/h, single lane change 3.5 m, 50 -> 40 km/h";
  m.default_vehicle = "vehicle-a";
  m.duration_s = 20.0;
  m.initial_speed_m_s = 40.0 / 3.6;
  m.speed_m_s = PiecewiseLinear({0.0, 2.0, 8.0, 11.5, 17.5, 20.0},
                                {40.0 / 3.6, 40.0 / 3.6, 50.0 / 3.6, 50.0 / 3.6, 40.0 / 3.6, 40.0 / 3.6});
  // The lane change starts where the vehicle is at 8 s on the reference profile, and lasts 3 s at 50 km/h.
  m.path = LanePath::single(m.speed_m_s.integral(0.0, 8.0), 3.0 * 50.0 / 3.6, 3.5);
  m.preview_time_s = 0.8;
  return m;
}

Maneuver lanechange_80(double mu, std::string name) {
  // Seed 001: single lane change at 80 km/h, driver with 0.8 s preview. Path: 3.5 m over 55 m after 2 s straight.
  Maneuver m;
  m.name = std::move(name);
  m.description = "seed 001: single lane change 3.5 m at 80 km/h, mu " + std::to_string(mu).substr(0, 4);
  m.default_vehicle = "vehicle-b";
  m.duration_s = 8.0;
  m.initial_speed_m_s = 80.0 / 3.6;
  m.mu = mu;
  m.speed_m_s = PiecewiseLinear({0.0}, {80.0 / 3.6});
  m.path = LanePath::single(2.0 * 80.0 / 3.6, 55.0, 3.5);
  m.preview_time_s = 0.8;
  m.upper_controller = UpperController::kLqrDyc;
  return m;
}

Maneuver slc_paper(double mu, double start_kmh, double length_m, std::string name) {
  // Seed 001's single lane change at the paper's severity, calibrated on our plant (vehicle-b, LQR upper level)
  // against the paper's published TWUO figures only (Tables IV-VII: TWUO's longitudinal / lateral slip energy and
  // the per-step sum over the wheels of squared workload usage): a speed ramp from start_kmh to 80 km/h over 4 s,
  // then a 3.5 m lane change over length_m starting where the reference profile is at 4 s, driver preview 0.3 s,
  // 9 s in all. Derivation and the calibration's numbers: docs/results-seed001.md ("Calibrated profiles").
  // MPCA's reduction against TWUO is an outcome of these runs, never a calibration target.
  const double ramp_s = 4.0;
  Maneuver m;
  m.name = std::move(name);
  m.description = "seed 001 at the paper's severity: " + std::to_string(static_cast<int>(start_kmh)) +
                  " -> 80 km/h in 4 s, lane change 3.5 m over " + std::to_string(length_m).substr(0, 4) + " m, mu " +
                  std::to_string(mu).substr(0, 4);
  m.default_vehicle = "vehicle-b";
  m.duration_s = 9.0;
  m.initial_speed_m_s = start_kmh / 3.6;
  m.mu = mu;
  m.speed_m_s = PiecewiseLinear({0.0, ramp_s}, {start_kmh / 3.6, 80.0 / 3.6});
  m.path = LanePath::single(m.speed_m_s.integral(0.0, ramp_s), length_m, 3.5);
  m.preview_time_s = 0.3;
  m.upper_controller = UpperController::kLqrDyc;
  return m;
}

Maneuver double_lane_change_80(double mu, std::string name) {
  // ISO 3888-1 double lane change course (reference parameters.md): sections of 15 / 30 / 25 / 25 / 15 m, the
  // third lane offset 3.5 m. The driver follows the centre line: straight through section 1, a half-cosine
  // transition over section 2, straight through section 3, back over section 4, straight through section 5.
  // Entered after 2 s at 80 km/h with the reference speed held, like seed 001's single lane change; 9 s in all.
  // Driver preview 0.5 s: the 0.8 s of seed 001's lane change cuts the course (its path left the cone lanes of
  // sections 1, 3 and 5 by 0.05 / 0.14 / 0.23 m at 80 km/h on mu 0.85); 0.5 s stays inside them on both roads
  // (test DoubleLaneChange.*, tests/seed001/test_dlc_gates.cpp). A harder test than lanechange-80 for the seed 001
  // comparison, not a seed's own maneuver.
  const double v = 80.0 / 3.6;
  const double x0 = 2.0 * v;
  Maneuver m;
  m.name = std::move(name);
  m.description = "ISO 3888-1 double lane change course (3.5 m) at 80 km/h, mu " + std::to_string(mu).substr(0, 4);
  m.default_vehicle = "vehicle-b";
  m.duration_s = 9.0;
  m.initial_speed_m_s = v;
  m.mu = mu;
  m.speed_m_s = PiecewiseLinear({0.0}, {v});
  LanePath p;
  p.transitions.push_back(LaneTransition{x0 + 15.0, 30.0, 3.5});
  p.transitions.push_back(LaneTransition{x0 + 15.0 + 30.0 + 25.0, 25.0, 0.0});
  m.path = p;
  m.preview_time_s = 0.5;
  m.upper_controller = UpperController::kLqrDyc;
  return m;
}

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

std::vector<std::string> builtin_maneuver_names() {
  return {"nedc",           "wltc-class3b",  "accel-lanechange-decel", "lanechange-80-high-mu", "lanechange-80-low-mu",
          "dlc-80-high-mu", "dlc-80-low-mu", "slc-paper-high-mu",      "slc-paper-low-mu"};
}

namespace builtin_cycles {
extern const std::string_view kWltcClass3bCsv;  // builtin_cycles.cpp, from data/wltc-class3b.csv
}  // namespace builtin_cycles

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

Maneuver wltc_class3b_maneuver() {
  // WLTC class 3b (UN GTR No. 15 / UN R154): the regulation's 1 Hz table (data/wltc-class3b.csv), driven as a
  // drive-cycle file is, linear between the samples.
  Maneuver m = parse_drive_cycle_csv(builtin_cycles::kWltcClass3bCsv, "wltc-class3b");
  m.name = "wltc-class3b";
  m.description = "WLTC class 3b (UN GTR No. 15), 0-1800 s, up to 131.3 km/h, straight road";
  m.default_vehicle = "vehicle-a";
  return m;
}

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

namespace {

/// Field-checked reading of a YAML maneuver file: every error names the file and the field.
class YamlReader {
 public:
  explicit YamlReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw std::runtime_error(source_ + ": " + field + ": " + what);
  }

  void only(const YAML::Node& node, const std::string& path, const std::set<std::string>& allowed) const {
    if (!node) {
      fail(path, "missing");
    }
    if (!node.IsMap()) {
      fail(path, "expected a map");
    }
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (!allowed.contains(key)) {
        std::string list;
        for (const auto& a : allowed) {
          list += (list.empty() ? "" : ", ") + a;
        }
        fail(path.empty() ? key : path + "." + key, "unknown field (expected one of " + list + ")");
      }
    }
  }

  [[nodiscard]] double number(const YAML::Node& node, const std::string& field) const {
    if (!node || !node.IsScalar()) {
      fail(field, node ? "expected a number" : "missing");
    }
    double x = 0.0;
    try {
      x = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(field, "not a number: '" + node.Scalar() + "'");
    }
    if (!std::isfinite(x)) {
      fail(field, "not finite");
    }
    return x;
  }

  [[nodiscard]] std::string text(const YAML::Node& node, const std::string& field) const {
    if (!node || !node.IsScalar()) {
      fail(field, node ? "expected a string" : "missing");
    }
    return node.Scalar();
  }

  [[nodiscard]] std::vector<double> numbers(const YAML::Node& node, const std::string& field) const {
    if (!node || !node.IsSequence() || node.size() == 0) {
      fail(field, node ? "expected a non-empty list of numbers" : "missing");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(number(node[i], field + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  /// A profile over time: `time_s` (starting at 0, strictly increasing) and the value list `value_key`.
  [[nodiscard]] PiecewiseLinear profile(const YAML::Node& node, const std::string& path, const std::string& value_key,
                                        double scale, bool non_negative) const {
    only(node, path, {"time_s", value_key});
    const std::vector<double> t = numbers(node["time_s"], path + ".time_s");
    std::vector<double> v = numbers(node[value_key], path + "." + value_key);
    if (v.size() != t.size()) {
      fail(path + "." + value_key,
           std::to_string(v.size()) + " values for " + std::to_string(t.size()) + " time_s samples");
    }
    if (t.front() != 0.0) {
      fail(path + ".time_s[0]", "the first sample must be at time_s = 0");
    }
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (i > 0 && !(t[i] > t[i - 1])) {
        fail(path + ".time_s[" + std::to_string(i) + "]", "not strictly increasing");
      }
      if (non_negative && v[i] < 0.0) {
        fail(path + "." + value_key + "[" + std::to_string(i) + "]", "must be >= 0");
      }
      v[i] *= scale;
    }
    return PiecewiseLinear(t, v);
  }

 private:
  std::string source_;
};

}  // namespace

Maneuver parse_maneuver_yaml(std::string_view text, std::string_view source) {
  const std::string src(source);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(src + ": not valid YAML: " + e.what());
  }
  const YamlReader r(src);
  if (!root.IsMap()) {
    r.fail("(top)", "expected a map with name, duration_s, speed and optionally path or steering_wheel");
  }
  r.only(root, "",
         {"name", "description", "vehicle", "duration_s", "mu", "initial_speed_kmh", "speed", "steering_wheel", "path",
          "upper_controller"});
  Maneuver m;
  m.name = r.text(root["name"], "name");
  m.description = root["description"] ? r.text(root["description"], "description") : "maneuver file " + src;
  m.default_vehicle = root["vehicle"] ? r.text(root["vehicle"], "vehicle") : "vehicle-a";
  if (m.default_vehicle != "vehicle-a" && m.default_vehicle != "vehicle-b") {
    r.fail("vehicle", "unknown preset '" + m.default_vehicle + "' (known: vehicle-a, vehicle-b)");
  }
  m.duration_s = r.number(root["duration_s"], "duration_s");
  if (!(m.duration_s > 0.0)) {
    r.fail("duration_s", "must be > 0");
  }
  if (root["mu"]) {
    m.mu = r.number(root["mu"], "mu");
    if (!(m.mu > 0.0 && m.mu <= 2.0)) {
      r.fail("mu", "must be in (0, 2]");
    }
  }
  m.speed_m_s = r.profile(root["speed"], "speed", "speed_kmh", 1.0 / 3.6, true);
  m.initial_speed_m_s = m.speed_m_s.value(0.0);
  if (root["initial_speed_kmh"]) {
    m.initial_speed_m_s = r.number(root["initial_speed_kmh"], "initial_speed_kmh") / 3.6;
    if (m.initial_speed_m_s < 0.0) {
      r.fail("initial_speed_kmh", "must be >= 0");
    }
  }
  if (root["steering_wheel"] && root["path"]) {
    r.fail("steering_wheel", "give either steering_wheel (open loop) or path (driver model), not both");
  }
  if (root["steering_wheel"]) {
    m.steering_wheel_rad = r.profile(root["steering_wheel"], "steering_wheel", "rad", 1.0, false);
  }
  if (root["path"]) {
    const YAML::Node path = root["path"];
    r.only(path, "path", {"preview_time_s", "transitions"});
    if (path["preview_time_s"]) {
      m.preview_time_s = r.number(path["preview_time_s"], "path.preview_time_s");
      if (!(m.preview_time_s > 0.0)) {
        r.fail("path.preview_time_s", "must be > 0");
      }
    }
    const YAML::Node trs = path["transitions"];
    if (!trs || !trs.IsSequence() || trs.size() == 0) {
      r.fail("path.transitions", trs ? "expected a non-empty list" : "missing");
    }
    LanePath lp;
    for (std::size_t i = 0; i < trs.size(); ++i) {
      const std::string f = "path.transitions[" + std::to_string(i) + "]";
      r.only(trs[i], f, {"x_start_m", "length_m", "to_offset_m"});
      lp.transitions.push_back(LaneTransition{r.number(trs[i]["x_start_m"], f + ".x_start_m"),
                                              r.number(trs[i]["length_m"], f + ".length_m"),
                                              r.number(trs[i]["to_offset_m"], f + ".to_offset_m")});
    }
    try {
      lp.validate(src);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
    m.path = lp;
  }
  if (root["upper_controller"]) {
    const std::string u = r.text(root["upper_controller"], "upper_controller");
    if (u == "p-yaw") {
      m.upper_controller = UpperController::kPYaw;
    } else if (u == "lqr-dyc") {
      m.upper_controller = UpperController::kLqrDyc;
    } else {
      r.fail("upper_controller", "unknown '" + u + "' (known: p-yaw, lqr-dyc)");
    }
  }
  return m;
}

Maneuver load_maneuver(std::string_view name_or_file) {
  const std::string n(name_or_file);
  if (n == "nedc") {
    return nedc_maneuver();
  }
  if (n == "wltc-class3b") {
    return wltc_class3b_maneuver();
  }
  if (n == "accel-lanechange-decel") {
    return accel_lanechange_decel();
  }
  if (n == "lanechange-80-high-mu") {
    return lanechange_80(0.85, n);
  }
  if (n == "lanechange-80-low-mu") {
    return lanechange_80(0.45, n);
  }
  if (n == "dlc-80-high-mu") {
    return double_lane_change_80(0.85, n);
  }
  if (n == "dlc-80-low-mu") {
    return double_lane_change_80(0.45, n);
  }
  if (n == "slc-paper-high-mu") {
    return slc_paper(0.85, 62.0, 31.0, n);
  }
  if (n == "slc-paper-low-mu") {
    return slc_paper(0.45, 68.0, 38.5, n);
  }
  const bool is_yaml = n.ends_with(".yaml") || n.ends_with(".yml");
  const bool looks_like_file = n.find('/') != std::string::npos || n.ends_with(".csv") || is_yaml;
  if (!looks_like_file) {
    std::string known;
    for (const auto& k : builtin_maneuver_names()) {
      known += (known.empty() ? "" : ", ") + k;
    }
    throw std::runtime_error("unknown scenario '" + n + "' (built-ins: " + known +
                             "; or a CSV drive-cycle file or a YAML maneuver file)");
  }
  std::ifstream f(n);
  if (!f) {
    throw std::runtime_error(n + (is_yaml ? ": cannot open maneuver file" : ": cannot open drive-cycle file"));
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return is_yaml ? parse_maneuver_yaml(ss.str(), n) : parse_drive_cycle_csv(ss.str(), n);
}

std::vector<ConeLane> iso3888_1_cone_lanes(double x_entry_m, double vehicle_width_m) {
  const double w = vehicle_width_m;
  return {ConeLane{x_entry_m, x_entry_m + 15.0, 0.0, 1.1 * w + 0.25},
          ConeLane{x_entry_m + 45.0, x_entry_m + 70.0, 3.5, 1.2 * w + 0.25},
          ConeLane{x_entry_m + 95.0, x_entry_m + 110.0, 0.0, 1.3 * w + 0.25}};
}

double cone_lane_excess_m(const std::vector<ConeLane>& lanes, double x_m, double y_m, double yaw_rad, double front_m,
                          double rear_m, double width_m) {
  double excess = -std::numeric_limits<double>::infinity();
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  for (const double lx : {front_m, -rear_m}) {
    for (const double ly : {0.5 * width_m, -0.5 * width_m}) {
      const double cx = x_m + lx * c - ly * s;
      const double cy = y_m + lx * s + ly * c;
      for (const ConeLane& lane : lanes) {
        if (cx >= lane.x_start_m && cx <= lane.x_end_m) {
          excess = std::max(excess, std::abs(cy - lane.centre_y_m) - 0.5 * lane.width_m);
        }
      }
    }
  }
  return excess;
}

}  // namespace ev4wd

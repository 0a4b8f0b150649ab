// YAML maneuver files (docs/maneuvers.md): every field checked, every error naming the file and the field.
#include "scenario/maneuver.hpp"

#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>

namespace ev4wd {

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

}  // namespace ev4wd

#include "params/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "params/presets.hpp"

namespace ev4wd {
namespace {

enum class Rule { kPositive, kNonNegative, kAny };

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw std::runtime_error(source_ + ": " + field + ": " + what);
  }

  /// Read a map node's numeric fields; every key of the node must be known.
  void numbers(const YAML::Node& node, const std::string& path,
               const std::map<std::string, std::pair<double*, Rule>>& fields, const std::set<std::string>& optional) {
    if (!node || !node.IsMap()) {
      fail(path, "missing section (expected a map)");
    }
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (fields.find(key) == fields.end()) {
        fail(path + "." + key, "unknown field");
      }
    }
    for (const auto& [key, target] : fields) {
      const std::string field = path + "." + key;
      const YAML::Node v = node[key];
      if (!v) {
        if (optional.count(key) != 0) {
          continue;
        }
        fail(field, "missing");
      }
      double x = 0.0;
      try {
        x = v.as<double>();
      } catch (const YAML::Exception&) {
        fail(field, "not a number");
      }
      if (!std::isfinite(x)) {
        fail(field, "not finite");
      }
      if (target.second == Rule::kPositive && !(x > 0.0)) {
        fail(field, "must be > 0 (got " + std::to_string(x) + ")");
      }
      if (target.second == Rule::kNonNegative && !(x >= 0.0)) {
        fail(field, "must be >= 0 (got " + std::to_string(x) + ")");
      }
      *target.first = x;
    }
  }

 private:
  std::string source_;
};

/// The power stage's losses (model/inverter_loss.hpp) and the inverter's own numbers. Switching energies either as
/// the datasheet's curve E(I) = a + b I + c I^2 (e_ts_* for E_on + E_off, e_rec_* for E_rec, with the current up to
/// which the curve holds) or as the linear model scaled from one reference point (e_on_off_j, e_rec_j at
/// ref_current_a), not both; the conduction parameters at 150 C, and optionally at 25 C with a junction temperature
/// in between.
void read_inverter_losses(Reader& r, const YAML::Node& node, const std::string& path, DriveParams& d) {
  InverterLossParams& l = d.inverter.losses;
  double e_on_off = 0.0;
  double e_rec = 0.0;
  double ref_current = 0.0;
  ForwardCharacteristics cold;
  double tj = InverterLossParams::kHotC;
  r.numbers(node, path,
            {{"vdc_v", {&d.inverter.vdc_v, Rule::kPositive}},
             {"series_r_ohm", {&d.inverter.series_r_ohm, Rule::kNonNegative}},
             {"v_ce0_v", {&l.hot.v_ce0_v, Rule::kNonNegative}},
             {"r_ce_ohm", {&l.hot.r_ce_ohm, Rule::kNonNegative}},
             {"v_f0_v", {&l.hot.v_f0_v, Rule::kNonNegative}},
             {"r_f_ohm", {&l.hot.r_f_ohm, Rule::kNonNegative}},
             {"v_ce0_25c_v", {&cold.v_ce0_v, Rule::kNonNegative}},
             {"r_ce_25c_ohm", {&cold.r_ce_ohm, Rule::kNonNegative}},
             {"v_f0_25c_v", {&cold.v_f0_v, Rule::kNonNegative}},
             {"r_f_25c_ohm", {&cold.r_f_ohm, Rule::kNonNegative}},
             {"junction_temperature_c", {&tj, Rule::kAny}},
             {"e_on_off_j", {&e_on_off, Rule::kNonNegative}},
             {"e_rec_j", {&e_rec, Rule::kNonNegative}},
             {"ref_current_a", {&ref_current, Rule::kPositive}},
             {"e_ts_a_j", {&l.igbt.a_j, Rule::kAny}},
             {"e_ts_b_j_per_a", {&l.igbt.b_j_per_a, Rule::kAny}},
             {"e_ts_c_j_per_a2", {&l.igbt.c_j_per_a2, Rule::kAny}},
             {"e_rec_a_j", {&l.diode.a_j, Rule::kAny}},
             {"e_rec_b_j_per_a", {&l.diode.b_j_per_a, Rule::kAny}},
             {"e_rec_c_j_per_a2", {&l.diode.c_j_per_a2, Rule::kAny}},
             {"rated_current_a", {&l.rated_current_a, Rule::kPositive}},
             {"ref_voltage_v", {&l.ref_voltage_v, Rule::kPositive}},
             {"voltage_exponent", {&l.voltage_exponent, Rule::kPositive}},
             {"f_sw_hz", {&l.f_sw_hz, Rule::kNonNegative}}},
            {"series_r_ohm",    "v_ce0_v",          "r_ce_ohm",        "v_f0_v",           "r_f_ohm",
             "v_ce0_25c_v",     "r_ce_25c_ohm",     "v_f0_25c_v",      "r_f_25c_ohm",      "junction_temperature_c",
             "e_on_off_j",      "e_rec_j",          "ref_current_a",   "e_ts_a_j",         "e_ts_b_j_per_a",
             "e_ts_c_j_per_a2", "e_rec_a_j",        "e_rec_b_j_per_a", "e_rec_c_j_per_a2", "rated_current_a",
             "ref_voltage_v",   "voltage_exponent", "f_sw_hz"});
  const auto given = [&node](const char* key) { return static_cast<bool>(node[key]); };
  // Conduction at two temperatures: all four 25 C numbers or none.
  const std::array<const char*, 4> cold_keys{"v_ce0_25c_v", "r_ce_25c_ohm", "v_f0_25c_v", "r_f_25c_ohm"};
  const auto n_cold = std::count_if(cold_keys.begin(), cold_keys.end(), given);
  if (n_cold != 0 && n_cold != 4) {
    for (const char* k : cold_keys) {
      if (!given(k)) {
        r.fail(path + "." + k,
               "missing: the 25 C column needs all of v_ce0_25c_v, r_ce_25c_ohm, v_f0_25c_v, r_f_25c_ohm");
      }
    }
  }
  l.has_cold = n_cold == 4;
  l.cold = cold;
  if (given("junction_temperature_c")) {
    if (!l.has_cold && tj != InverterLossParams::kHotC) {
      r.fail(path + ".junction_temperature_c",
             "the conduction parameters are given at 150 C only (add the 25 C column to use another temperature)");
    }
    if (tj < InverterLossParams::kColdC || tj > InverterLossParams::kHotC) {
      r.fail(path + ".junction_temperature_c",
             "must be in [25, 150] C, the datasheet's columns (got " + std::to_string(tj) + ")");
    }
  }
  l.junction_temperature_c = tj;
  // Switching energies: the curve or the linear model.
  const std::array<const char*, 6> curve_keys{"e_ts_a_j",  "e_ts_b_j_per_a",  "e_ts_c_j_per_a2",
                                              "e_rec_a_j", "e_rec_b_j_per_a", "e_rec_c_j_per_a2"};
  const auto n_curve = std::count_if(curve_keys.begin(), curve_keys.end(), given);
  const bool linear = given("e_on_off_j") || given("e_rec_j") || given("ref_current_a");
  if (n_curve != 0 && linear) {
    r.fail(path + (given("e_on_off_j") ? ".e_on_off_j"
                   : given("e_rec_j")  ? ".e_rec_j"
                                       : ".ref_current_a"),
           "the switching energies are given twice: as the curve (e_ts_*, e_rec_*_j...) and as the linear model "
           "(e_on_off_j, e_rec_j, ref_current_a); keep one");
  }
  if (n_curve != 0) {
    for (const char* k : curve_keys) {
      if (!given(k)) {
        r.fail(path + "." + k, "missing: the switching-energy curve needs a, b and c of both devices");
      }
    }
    if (!given("rated_current_a")) {
      r.fail(path + ".rated_current_a", "missing: the current up to which the switching-energy curve holds");
    }
    // E(I) = a + b I + c I^2 >= 0 and non-decreasing on [0, rated]: a >= 0, b >= 0, b + 2 c rated >= 0.
    const double rated = l.rated_current_a;
    const std::array<std::pair<const char*, const SwitchingEnergy*>, 2> curves{
        {{"e_ts", &l.igbt}, {"e_rec", &l.diode}}};
    for (const auto& [name, e] : curves) {
      if (e->a_j < 0.0) {
        r.fail(path + "." + name + "_a_j", "must be >= 0: a switching energy at zero current below zero");
      }
      if (e->b_j_per_a < 0.0 || e->b_j_per_a + 2.0 * e->c_j_per_a2 * rated < 0.0) {
        r.fail(path + "." + name + (e->b_j_per_a < 0.0 ? "_b_j_per_a" : "_c_j_per_a2"),
               "the switching energy would fall with current below rated_current_a = " + std::to_string(rated) +
                   " A (need b >= 0 and b + 2 c rated >= 0)");
      }
    }
    if (d.motor.i_max_a > rated) {
      r.fail(path + ".rated_current_a",
             "below the motor's i_max_a (" + std::to_string(d.motor.i_max_a) +
                 " A): the switching-energy curve would be used beyond the currents it holds for");
    }
  } else if (linear) {
    // AN2008-03's linear scaling from the reference point: E = E_ref I / I_ref.
    if (!given("ref_current_a")) {
      r.fail(path + ".ref_current_a", "missing: the current of e_on_off_j and e_rec_j");
    }
    if (given("rated_current_a")) {
      r.fail(path + ".rated_current_a", "only with the switching-energy curve (e_ts_*, e_rec_*)");
    }
    l.igbt = SwitchingEnergy{0.0, e_on_off / ref_current, 0.0};
    l.diode = SwitchingEnergy{0.0, e_rec / ref_current, 0.0};
  }
}

DriveParams read_drive(Reader& r, const YAML::Node& node, const std::string& path) {
  if (!node || !node.IsMap()) {
    r.fail(path, "missing section (expected motor and inverter)");
  }
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (key != "motor" && key != "inverter") {
      r.fail(path + "." + key, "unknown field");
    }
  }
  DriveParams d;
  double pole_pairs = 0.0;
  MotorParams& m = d.motor;
  r.numbers(node["motor"], path + ".motor",
            {{"pole_pairs", {&pole_pairs, Rule::kPositive}},
             {"psi_f_wb", {&m.psi_f_wb, Rule::kPositive}},
             {"rs_ohm", {&m.rs_ohm, Rule::kPositive}},
             {"ld_h", {&m.ld_h, Rule::kPositive}},
             {"lq_h", {&m.lq_h, Rule::kPositive}},
             {"ke_s", {&m.ke_s, Rule::kNonNegative}},
             {"kh_s_rad_s", {&m.kh_s_rad_s, Rule::kNonNegative}},
             {"iron_omega_e_floor_rad_s", {&m.iron_omega_e_floor_rad_s, Rule::kPositive}},
             {"i_max_a", {&m.i_max_a, Rule::kPositive}},
             {"power_max_w", {&m.power_max_w, Rule::kNonNegative}}},
            {"iron_omega_e_floor_rad_s", "power_max_w"});
  if (pole_pairs != std::floor(pole_pairs)) {
    r.fail(path + ".motor.pole_pairs", "must be a whole number");
  }
  m.pole_pairs = static_cast<int>(pole_pairs);
  if (m.ke_s == 0.0 && m.kh_s_rad_s == 0.0) {
    r.fail(path + ".motor.ke_s", "ke_s and kh_s_rad_s are both 0: the iron-loss resistance would be infinite");
  }
  read_inverter_losses(r, node["inverter"], path + ".inverter", d);
  return d;
}

}  // namespace

VehicleParams parse_vehicle_params(std::string_view yaml_text, std::string_view source) {
  Reader r{std::string(source)};
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string(source) + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) {
    r.fail("(top)", "expected a map with name, chassis, tire (optional), drives");
  }
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "name" && key != "chassis" && key != "tire" && key != "drives") {
      r.fail(key, "unknown field");
    }
  }
  VehicleParams p;
  if (!root["name"]) {
    r.fail("name", "missing");
  }
  p.name = root["name"].as<std::string>();
  r.numbers(root["chassis"], "chassis",
            {{"mass_kg", {&p.mass_kg, Rule::kPositive}},
             {"iz_kg_m2", {&p.iz_kg_m2, Rule::kPositive}},
             {"lf_m", {&p.lf_m, Rule::kPositive}},
             {"lr_m", {&p.lr_m, Rule::kPositive}},
             {"track_m", {&p.track_m, Rule::kPositive}},
             {"cg_height_m", {&p.cg_height_m, Rule::kNonNegative}},
             {"wheel_radius_m", {&p.wheel_radius_m, Rule::kPositive}},
             {"wheel_inertia_kg_m2", {&p.wheel_inertia_kg_m2, Rule::kPositive}},
             {"drag_coefficient", {&p.drag_coefficient, Rule::kNonNegative}},
             {"frontal_area_m2", {&p.frontal_area_m2, Rule::kNonNegative}},
             {"air_density_kg_m3", {&p.air_density_kg_m3, Rule::kNonNegative}},
             {"rolling_coefficient", {&p.rolling_coefficient, Rule::kNonNegative}},
             {"steering_ratio", {&p.steering_ratio, Rule::kPositive}},
             {"load_transfer_time_constant_s", {&p.load_transfer_time_constant_s, Rule::kNonNegative}},
             {"low_speed_slip_floor_m_s", {&p.low_speed_slip_floor_m_s, Rule::kPositive}}},
            {"load_transfer_time_constant_s", "low_speed_slip_floor_m_s"});
  if (root["tire"]) {
    TireParams& t = p.tire;
    std::map<std::string, std::pair<double*, Rule>> f{
        {"p_cx1", {&t.p_cx1, Rule::kPositive}}, {"p_dx1", {&t.p_dx1, Rule::kPositive}},
        {"p_ex1", {&t.p_ex1, Rule::kAny}},      {"p_kx1", {&t.p_kx1, Rule::kPositive}},
        {"p_hx1", {&t.p_hx1, Rule::kAny}},      {"p_vx1", {&t.p_vx1, Rule::kAny}},
        {"r_bx1", {&t.r_bx1, Rule::kAny}},      {"r_bx2", {&t.r_bx2, Rule::kAny}},
        {"r_cx1", {&t.r_cx1, Rule::kAny}},      {"r_ex1", {&t.r_ex1, Rule::kAny}},
        {"r_hx1", {&t.r_hx1, Rule::kAny}},      {"p_cy1", {&t.p_cy1, Rule::kPositive}},
        {"p_dy1", {&t.p_dy1, Rule::kPositive}}, {"p_ey1", {&t.p_ey1, Rule::kAny}},
        {"p_ky1", {&t.p_ky1, Rule::kAny}},      {"r_by1", {&t.r_by1, Rule::kAny}},
        {"r_by2", {&t.r_by2, Rule::kAny}},      {"r_by3", {&t.r_by3, Rule::kAny}},
        {"r_cy1", {&t.r_cy1, Rule::kAny}},      {"r_ey1", {&t.r_ey1, Rule::kAny}},
        {"r_hy1", {&t.r_hy1, Rule::kAny}},      {"r_vy1", {&t.r_vy1, Rule::kAny}},
        {"r_vy4", {&t.r_vy4, Rule::kAny}},      {"r_vy5", {&t.r_vy5, Rule::kAny}},
        {"r_vy6", {&t.r_vy6, Rule::kAny}}};
    r.numbers(root["tire"], "tire", f, {});
    if (!(t.p_ky1 < 0.0)) {
      r.fail("tire.p_ky1", "must be < 0 (CommonRoad / PAC2002 sign convention)");
    }
  }
  const YAML::Node drives = root["drives"];
  if (!drives || !drives.IsMap()) {
    r.fail("drives", "missing section (expected front and rear)");
  }
  for (const auto& kv : drives) {
    const std::string key = kv.first.as<std::string>();
    if (key != "front" && key != "rear") {
      r.fail("drives." + key, "unknown field (expected front, rear)");
    }
  }
  const DriveParams front = read_drive(r, drives["front"], "drives.front");
  const DriveParams rear = read_drive(r, drives["rear"], "drives.rear");
  p.drives = {front, front, rear, rear};
  return p;
}

VehicleParams load_vehicle_params(const std::string& path) {
  std::ifstream f(path);
  if (!f) {
    throw std::runtime_error(path + ": cannot open vehicle parameter file");
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_vehicle_params(ss.str(), path);
}

VehicleParams vehicle_from_name_or_file(const std::string& name_or_path) {
  if (name_or_path == "vehicle-a" || name_or_path == "vehicle-b" || name_or_path == "vehicle-a-inv") {
    return vehicle_preset(name_or_path);
  }
  return load_vehicle_params(name_or_path);
}

}  // namespace ev4wd

// The built-in maneuvers by name: the seeds' drive cycles and lane changes and the ISO 3888-1 double lane
// change (docs/maneuvers.md).
#include "scenario/builtin.hpp"

#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ev4wd {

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
  // (test DoubleLaneChange.*, tests/sim/test_dlc_gates.cpp). A harder test than lanechange-80 for the seed 001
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

}  // namespace

std::vector<std::string> builtin_maneuver_names() {
  return {"nedc",           "wltc-class3b",  "accel-lanechange-decel", "lanechange-80-high-mu", "lanechange-80-low-mu",
          "dlc-80-high-mu", "dlc-80-low-mu", "slc-paper-high-mu",      "slc-paper-low-mu"};
}

namespace builtin_cycles {
extern const std::string_view kWltcClass3bCsv;  // builtin_cycles.cpp, from data/wltc-class3b.csv
}  // namespace builtin_cycles

Maneuver wltc_class3b_maneuver() {
  // WLTC class 3b (UN GTR No. 15 / UN R154): the regulation's 1 Hz table (data/wltc-class3b.csv), driven as a
  // drive-cycle file is, linear between the samples.
  Maneuver m = parse_drive_cycle_csv(builtin_cycles::kWltcClass3bCsv, "wltc-class3b");
  m.name = "wltc-class3b";
  m.description = "WLTC class 3b (UN GTR No. 15), 0-1800 s, up to 131.3 km/h, straight road";
  m.default_vehicle = "vehicle-a";
  return m;
}

std::optional<Maneuver> builtin_maneuver(std::string_view name) {
  const std::string n(name);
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
  return std::nullopt;
}

}  // namespace ev4wd

// Maneuvers as data: a speed profile in time, and either an open-loop steering profile in time or a path that the
// driver follows. Built-ins (by name), user drive cycles from CSV and full maneuver files in YAML.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ev4wd {

/// Piecewise-linear function of one variable through breakpoints (x strictly increasing), held flat outside.
class PiecewiseLinear {
 public:
  PiecewiseLinear() = default;
  PiecewiseLinear(std::vector<double> x, std::vector<double> y);  ///< throws std::invalid_argument
  [[nodiscard]] double value(double x) const;
  [[nodiscard]] double slope(double x) const;  ///< right-hand derivative
  [[nodiscard]] double integral(double x0, double x1) const;
  [[nodiscard]] bool empty() const { return x_.empty(); }
  [[nodiscard]] double front_x() const { return x_.front(); }
  [[nodiscard]] double back_x() const { return x_.back(); }
  [[nodiscard]] const std::vector<double>& xs() const { return x_; }
  [[nodiscard]] const std::vector<double>& ys() const { return y_; }

 private:
  [[nodiscard]] std::size_t segment(double x) const;
  std::vector<double> x_;
  std::vector<double> y_;
};

/// One lateral transition of a lane path: y moves from the level before it to `to_offset_m` along a half cosine
/// over [x_start_m, x_start_m + length_m] (zero lateral slope at both ends).
struct LaneTransition {
  double x_start_m = 0.0;
  double length_m = 40.0;
  double to_offset_m = 3.5;
};

/// A lane path y(X) over the ground X axis: y = 0 before the first transition, straight between transitions, held
/// after the last. One transition is a single lane change, two are a double lane change (ISO 3888-1 shape).
struct LanePath {
  std::vector<LaneTransition> transitions;  ///< in X order, not overlapping
  [[nodiscard]] double y_m(double x_m) const;
  /// A single lane change of `offset_m` over [x_start_m, x_start_m + length_m].
  static LanePath single(double x_start_m, double length_m, double offset_m);
  /// Throws std::invalid_argument naming `source` and the transition when lengths are not positive, values not
  /// finite, or transitions overlap or are out of order.
  void validate(const std::string& source) const;
};

/// The upper-level yaw controller a maneuver is meant to be driven with (the motion layer's default for it).
enum class UpperController {
  kPYaw,    ///< seed 000: Mz = Iz (dr_ref/dt + kp e_r) around the 2-DOF reference model
  kLqrDyc,  ///< seed 001: LQR direct-yaw-moment control (eqs. 1-4, 11-14), common/control/lqr_dyc.hpp
};

struct Maneuver {
  std::string name;
  std::string description;
  std::string default_vehicle;  ///< "vehicle-a" or "vehicle-b"
  double duration_s = 0.0;
  double initial_speed_m_s = 0.0;
  double mu = 1.0;                     ///< road adhesion
  PiecewiseLinear speed_m_s;           ///< reference speed over time
  PiecewiseLinear steering_wheel_rad;  ///< open-loop steering over time (empty: none)
  std::optional<LanePath> path;        ///< path to follow (driver model with preview)
  double preview_time_s = 0.8;         ///< driver preview (seed 001: 0.8 s)
  UpperController upper_controller = UpperController::kPYaw;
};

/// Names of the built-in maneuvers.
std::vector<std::string> builtin_maneuver_names();

/// A built-in maneuver by name, or a file by path (anything with a '/' or ending in .csv, .yaml or .yml): a CSV
/// drive cycle or a YAML maneuver file. Throws std::runtime_error naming the scenario, file, line or field on bad
/// input.
Maneuver load_maneuver(std::string_view name_or_file);

/// Parse a drive-cycle CSV: header with time_s and one of speed_kmh / speed_m_s, optionally one of
/// steering_wheel_rad / steering_wheel_deg; any other column, or two columns for one quantity, is refused, and so
/// is a file without a header line. '#' lines are comments. Time must be strictly increasing, values finite,
/// speeds >= 0. `source` names the file in error messages.
Maneuver parse_drive_cycle_csv(std::string_view text, std::string_view source);

/// Parse a YAML maneuver file (format in docs/maneuvers.md): name, description, vehicle, duration_s, mu,
/// initial_speed_kmh, speed (time_s + speed_kmh lists), optional steering_wheel (time_s + rad lists) or path
/// (preview_time_s + transitions), upper_controller (p-yaw or lqr-dyc). Unknown fields are errors. `source` names
/// the file in error messages, with the field.
Maneuver parse_maneuver_yaml(std::string_view text, std::string_view source);

/// The NEDC urban cycle (ECE-15), 0-195 s breakpoints, as in reference nedc-ece15.csv.
Maneuver nedc_maneuver();
/// The WLTC class 3b drive cycle (built-in `wltc-class3b`).
Maneuver wltc_class3b_maneuver();

/// The stretch [t0_s, t1_s] of a drive cycle's speed profile as a maneuver of its own, starting at the cycle's
/// speed at t0_s (its breakpoints inside the stretch, shifted by t0_s). Throws std::invalid_argument if fewer than two
/// breakpoints fall inside. For studying and testing the hard parts of a long cycle.
Maneuver drive_cycle_window(const Maneuver& cycle, double t0_s, double t1_s);

/// A lane marked by cones: for x in [x_start_m, x_end_m] the vehicle's footprint must stay within
/// |y - centre_y_m| <= width_m / 2.
struct ConeLane {
  double x_start_m = 0.0;
  double x_end_m = 0.0;
  double centre_y_m = 0.0;
  double width_m = 0.0;
};

/// The cone lanes of the ISO 3888-1 double lane change (reference parameters.md) entered at x_entry_m, for a
/// vehicle of width w: section 1 (15 m, width 1.1 w + 0.25 m, centred on y = 0), section 3 (from 45 m to 70 m,
/// 1.2 w + 0.25 m, centred on the 3.5 m offset, as the built-in's centre line), section 5 (from 95 m to 110 m,
/// 1.3 w + 0.25 m, on y = 0). Sections 2 and 4 have no cones.
std::vector<ConeLane> iso3888_1_cone_lanes(double x_entry_m, double vehicle_width_m);

/// How far (m) the vehicle's footprint is outside the cone lanes at the pose (x, y, yaw): the rectangle from
/// rear_m behind to front_m ahead of (x, y) and width_m wide, its four corners checked against the lane whose
/// x range holds them. Negative: inside, by that margin; -inf when no corner is in a lane.
double cone_lane_excess_m(const std::vector<ConeLane>& lanes, double x_m, double y_m, double yaw_rad, double front_m,
                          double rear_m, double width_m);

}  // namespace ev4wd

// Maneuvers as data: the NEDC trace, built-ins, and drive-cycle CSV validation.
#include <gtest/gtest.h>

#include <algorithm>

#include "scenario/maneuver.hpp"

namespace ev4wd {
namespace {

TEST(Nedc, TraceIntegratesTo1014MetresWithinOnePercent) {
  const Maneuver m = nedc_maneuver();
  EXPECT_NEAR(m.speed_m_s.integral(0.0, 195.0), 1014.6, 0.01 * 1014.6);
  EXPECT_DOUBLE_EQ(m.duration_s, 195.0);
}

TEST(Nedc, EmbeddedBreakpointsEqualTheShippedCsv) {
  const Maneuver embedded = nedc_maneuver();
  const Maneuver file = load_maneuver(std::string(EV4WD_SOURCE_DIR) + "/deploy/maneuvers/nedc-ece15.csv");
  ASSERT_EQ(file.speed_m_s.xs().size(), embedded.speed_m_s.xs().size());
  for (std::size_t i = 0; i < file.speed_m_s.xs().size(); ++i) {
    EXPECT_DOUBLE_EQ(file.speed_m_s.xs()[i], embedded.speed_m_s.xs()[i]);
    EXPECT_NEAR(file.speed_m_s.ys()[i], embedded.speed_m_s.ys()[i], 1e-12);
  }
}

// UN GTR No. 15: class 3b covers 23.27 km in 1800 s at up to 131.3 km/h; our table's header gives 23266.3 m.
TEST(Wltc, Class3bIsTheRegulationsTraceOf23266MetresUpTo131KmH) {
  const Maneuver m = load_maneuver("wltc-class3b");
  EXPECT_DOUBLE_EQ(m.duration_s, 1800.0);
  EXPECT_NEAR(m.speed_m_s.integral(0.0, 1800.0), 23266.3, 0.1);
  double v_max = 0.0;
  for (double v : m.speed_m_s.ys()) {
    v_max = std::max(v_max, v);
  }
  EXPECT_NEAR(v_max * 3.6, 131.3, 1e-9);
  EXPECT_EQ(m.speed_m_s.xs().size(), 1801U);  // 1 Hz, 0..1800 s
  EXPECT_EQ(m.default_vehicle, "vehicle-a");
  EXPECT_FALSE(m.path.has_value());
}

TEST(Wltc, AWindowIsTheCyclesStretchFromItsSpeedThere) {
  const Maneuver wltc = load_maneuver("wltc-class3b");
  const Maneuver w = drive_cycle_window(wltc, 790.0, 800.0);
  EXPECT_DOUBLE_EQ(w.duration_s, 10.0);
  EXPECT_DOUBLE_EQ(w.initial_speed_m_s, wltc.speed_m_s.value(790.0));
  for (double t = 0.0; t <= 10.0; t += 0.25) {
    EXPECT_NEAR(w.speed_m_s.value(t), wltc.speed_m_s.value(790.0 + t), 1e-12) << t;
  }
  EXPECT_NEAR(w.speed_m_s.integral(0.0, 10.0), wltc.speed_m_s.integral(790.0, 800.0), 1e-9);
  EXPECT_THROW((void)drive_cycle_window(wltc, 790.2, 790.8), std::invalid_argument);
}

TEST(Maneuvers, EveryBuiltInLoadsWithItsDefaultVehicle) {
  for (const std::string& name : builtin_maneuver_names()) {
    const Maneuver m = load_maneuver(name);
    EXPECT_EQ(m.name, name);
    EXPECT_TRUE(m.default_vehicle == "vehicle-a" || m.default_vehicle == "vehicle-b");
    EXPECT_GT(m.duration_s, 0.0);
  }
  EXPECT_DOUBLE_EQ(load_maneuver("lanechange-80-high-mu").mu, 0.85);
  EXPECT_DOUBLE_EQ(load_maneuver("lanechange-80-low-mu").mu, 0.45);
  const Maneuver seed000 = load_maneuver("accel-lanechange-decel");
  ASSERT_TRUE(seed000.path.has_value());
  ASSERT_EQ(seed000.path->transitions.size(), 1U);
  const LaneTransition& tr = seed000.path->transitions.front();
  EXPECT_DOUBLE_EQ(seed000.path->y_m(tr.x_start_m + tr.length_m), 3.5);
}

TEST(LanePath, HalfCosineTransitionsAreContinuousWithFlatEnds) {
  LanePath p;
  p.transitions = {LaneTransition{10.0, 30.0, 3.5}, LaneTransition{65.0, 25.0, 0.0}};
  p.validate("test");
  EXPECT_DOUBLE_EQ(p.y_m(-5.0), 0.0);
  EXPECT_DOUBLE_EQ(p.y_m(10.0), 0.0);
  EXPECT_NEAR(p.y_m(25.0), 1.75, 1e-12);  // half way through the first transition
  EXPECT_DOUBLE_EQ(p.y_m(40.0), 3.5);
  EXPECT_DOUBLE_EQ(p.y_m(50.0), 3.5);
  EXPECT_NEAR(p.y_m(77.5), 1.75, 1e-12);
  EXPECT_DOUBLE_EQ(p.y_m(90.0), 0.0);
  EXPECT_DOUBLE_EQ(p.y_m(500.0), 0.0);
  // Continuity and zero slope at the transition ends: finite differences either side.
  for (const double x : {10.0, 40.0, 65.0, 90.0}) {
    EXPECT_NEAR(p.y_m(x + 1e-6), p.y_m(x - 1e-6), 1e-9) << x;
    EXPECT_NEAR((p.y_m(x + 1e-3) - p.y_m(x)) / 1e-3, 0.0, 1e-2) << x;
  }
}

TEST(LanePath, OverlappingOrBadTransitionsAreRejectedByIndex) {
  LanePath overlap;
  overlap.transitions = {LaneTransition{10.0, 30.0, 3.5}, LaneTransition{30.0, 25.0, 0.0}};
  try {
    overlap.validate("course.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("course.yaml: path.transitions[1]"), std::string::npos) << e.what();
  }
  LanePath zero;
  zero.transitions = {LaneTransition{10.0, 0.0, 3.5}};
  EXPECT_THROW(zero.validate("course.yaml"), std::invalid_argument);
}

TEST(Maneuvers, DoubleLaneChangeFollowsTheIso38881Sections) {
  const Maneuver m = load_maneuver("dlc-80-high-mu");
  EXPECT_DOUBLE_EQ(m.mu, 0.85);
  EXPECT_DOUBLE_EQ(load_maneuver("dlc-80-low-mu").mu, 0.45);
  EXPECT_EQ(m.upper_controller, UpperController::kLqrDyc);
  ASSERT_TRUE(m.path.has_value());
  const double x0 = 2.0 * 80.0 / 3.6;  // course entry after 2 s at 80 km/h
  // Sections 1, 3 and 5 (15, 25, 15 m) are straight at 0, 3.5 and 0 m; sections 2 and 4 (30, 25 m) transition.
  for (const double x : {x0, x0 + 7.5, x0 + 15.0}) {
    EXPECT_DOUBLE_EQ(m.path->y_m(x), 0.0) << x;
  }
  for (const double x : {x0 + 45.0, x0 + 57.5, x0 + 70.0}) {
    EXPECT_DOUBLE_EQ(m.path->y_m(x), 3.5) << x;
  }
  for (const double x : {x0 + 95.0, x0 + 110.0}) {
    EXPECT_DOUBLE_EQ(m.path->y_m(x), 0.0) << x;
  }
  EXPECT_NEAR(m.path->y_m(x0 + 30.0), 1.75, 1e-12);
  EXPECT_NEAR(m.path->y_m(x0 + 82.5), 1.75, 1e-12);
  // The course is passed before the run ends.
  EXPECT_GT(m.speed_m_s.integral(0.0, m.duration_s), x0 + 110.0);
}

TEST(ManeuverYaml, ShippedDoubleLaneChangeFileEqualsTheBuiltIn) {
  const Maneuver b = load_maneuver("dlc-80-high-mu");
  const Maneuver f = load_maneuver(std::string(EV4WD_SOURCE_DIR) + "/deploy/maneuvers/dlc-80-high-mu.yaml");
  EXPECT_EQ(f.name, b.name);
  EXPECT_EQ(f.description, b.description);
  EXPECT_EQ(f.default_vehicle, b.default_vehicle);
  EXPECT_DOUBLE_EQ(f.duration_s, b.duration_s);
  EXPECT_DOUBLE_EQ(f.mu, b.mu);
  EXPECT_NEAR(f.initial_speed_m_s, b.initial_speed_m_s, 1e-12);
  EXPECT_EQ(f.upper_controller, b.upper_controller);
  EXPECT_DOUBLE_EQ(f.preview_time_s, b.preview_time_s);
  ASSERT_TRUE(f.path.has_value());
  ASSERT_EQ(f.path->transitions.size(), b.path->transitions.size());
  for (std::size_t i = 0; i < b.path->transitions.size(); ++i) {
    EXPECT_NEAR(f.path->transitions[i].x_start_m, b.path->transitions[i].x_start_m, 1e-9) << i;
    EXPECT_DOUBLE_EQ(f.path->transitions[i].length_m, b.path->transitions[i].length_m) << i;
    EXPECT_DOUBLE_EQ(f.path->transitions[i].to_offset_m, b.path->transitions[i].to_offset_m) << i;
  }
  for (double t = 0.0; t <= b.duration_s; t += 0.5) {
    EXPECT_NEAR(f.speed_m_s.value(t), b.speed_m_s.value(t), 1e-12) << t;
  }
}

/// `parse` must refuse `text` with an error naming `source` and containing `needle`.
template <typename Parse>
void expect_refused(Parse parse, const std::string& text, const std::string& source, const std::string& needle) {
  try {
    (void)parse(text, source);
    FAIL() << "accepted: " << text;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(source), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

void expect_yaml_error(const std::string& yaml, const std::string& needle) {
  expect_refused(parse_maneuver_yaml, yaml, "m.yaml", needle);
}

TEST(ManeuverYaml, BadFilesGetErrorsNamingFileAndField) {
  const std::string ok_speed = "speed: {time_s: [0, 5], speed_kmh: [0, 50]}\n";
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed + "colour: red\n", "colour: unknown field");
  expect_yaml_error("duration_s: 5\n" + ok_speed, "name: missing");
  expect_yaml_error("name: x\nduration_s: -1\n" + ok_speed, "duration_s: must be > 0");
  expect_yaml_error("name: x\nduration_s: five\n" + ok_speed, "duration_s: not a number");
  expect_yaml_error("name: x\nduration_s: 5\nspeed: {time_s: [0, 5], speed_kmh: [0]}\n", "speed.speed_kmh: 1 values");
  expect_yaml_error("name: x\nduration_s: 5\nspeed: {time_s: [1, 5], speed_kmh: [0, 1]}\n", "speed.time_s[0]");
  expect_yaml_error("name: x\nduration_s: 5\nspeed: {time_s: [0, 0], speed_kmh: [0, 1]}\n",
                    "speed.time_s[1]: not strictly increasing");
  expect_yaml_error("name: x\nduration_s: 5\nspeed: {time_s: [0, 5], speed_kmh: [0, -1]}\n",
                    "speed.speed_kmh[1]: must be >= 0");
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed + "mu: 0\n", "mu: must be in");
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed + "vehicle: truck\n", "vehicle: unknown preset");
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed + "upper_controller: pid\n", "upper_controller: unknown");
  expect_yaml_error(
      "name: x\nduration_s: 5\n" + ok_speed + "path: {transitions: [{x_start_m: 0, length_m: 0, to_offset_m: 1}]}\n",
      "path.transitions[0]: length_m must be > 0");
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed + "path: {transitions: [{x_start_m: 0, length_m: 5}]}\n",
                    "path.transitions[0].to_offset_m: missing");
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed +
                        "path: {transitions: [{x_start_m: 0, length_m: 9, to_offset_m: 1}, "
                        "{x_start_m: 5, length_m: 9, to_offset_m: 0}]}\n",
                    "path.transitions[1]: starts at");
  expect_yaml_error("name: x\nduration_s: 5\n" + ok_speed +
                        "steering_wheel: {time_s: [0], rad: [0]}\n"
                        "path: {transitions: [{x_start_m: 0, length_m: 9, to_offset_m: 1}]}\n",
                    "not both");
  expect_yaml_error("name: [x\n", "not valid YAML");
}

TEST(ManeuverYaml, AMissingRequiredMapIsNamedAsMissing) {
  expect_yaml_error("name: x\nduration_s: 5\n", "m.yaml: speed: missing");
  expect_yaml_error("name: x\nduration_s: 5\nspeed: 5\n", "m.yaml: speed: expected a map");
  expect_yaml_error("name: x\nduration_s: 5\nspeed: {speed_kmh: [0, 1]}\n", "m.yaml: speed.time_s: missing");
}

TEST(ManeuverYaml, MinimalFileTakesDefaultsAndOpenLoopSteering) {
  const Maneuver m = parse_maneuver_yaml(
      "name: ramp\nduration_s: 10\nspeed: {time_s: [0, 10], speed_kmh: [36, 72]}\n"
      "steering_wheel: {time_s: [0, 10], rad: [0, 1]}\n",
      "ramp.yaml");
  EXPECT_EQ(m.name, "ramp");
  EXPECT_EQ(m.default_vehicle, "vehicle-a");
  EXPECT_DOUBLE_EQ(m.mu, 1.0);
  EXPECT_DOUBLE_EQ(m.initial_speed_m_s, 10.0);
  EXPECT_NEAR(m.speed_m_s.value(5.0), 15.0, 1e-12);
  EXPECT_NEAR(m.steering_wheel_rad.value(5.0), 0.5, 1e-12);
  EXPECT_FALSE(m.path.has_value());
  EXPECT_EQ(m.upper_controller, UpperController::kPYaw);
}

TEST(Maneuvers, UnknownNameSaysWhatIsKnown) {
  try {
    (void)load_maneuver("nedc2");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("accel-lanechange-decel"), std::string::npos);
  }
}

void expect_error(const std::string& csv, const std::string& needle) {
  expect_refused(parse_drive_cycle_csv, csv, "cycle.csv", needle);
}

TEST(DriveCycleCsv, BadFilesGetErrorsNamingFileLineAndField) {
  expect_error("time_s,speed_kmh\n0,0\n2,10\n1,5\n", "cycle.csv:4: time_s not strictly increasing");
  expect_error("time_s,speed_kmh\n0,0\n1,nan\n", "cycle.csv:3: field speed_kmh: not finite");
  expect_error("time_s,speed_kmh\n0,0\n1,abc\n", "field speed_kmh: not a number");
  expect_error("time_s\n0\n1\n", "missing column speed_kmh or speed_m_s");
  expect_error("speed_kmh\n0\n1\n", "missing column time_s");
  expect_error("time_s,speed_kmh\n0,0\n1\n", "cycle.csv:3: expected 2 fields");
  expect_error("time_s,speed_kmh\n0,0\n", "at least two samples");
  expect_error("time_s,speed_kmh\n0,0\n1,-3\n", "speed must be >= 0");
}

TEST(DriveCycleCsv, AnUnknownColumnIsRefusedWithTheAcceptedNames) {
  // A misspelt steering column would otherwise run the cycle straight.
  expect_error("time_s,speed_kmh,steering_wheel_degs\n0,0,0\n1,5,10\n",
               "cycle.csv:1: unknown column 'steering_wheel_degs' (accepted: time_s, speed_kmh, speed_m_s, "
               "steering_wheel_rad, steering_wheel_deg)");
  expect_error("# c\nTime_s,speed_kmh\n0,0\n1,5\n", "cycle.csv:2: unknown column 'Time_s'");
  expect_error("time_s,speed_kmh,\n0,0,\n1,5,\n", "cycle.csv:1: unknown column ''");
}

TEST(DriveCycleCsv, AQuantityGivenTwiceIsRefused) {
  expect_error("time_s,speed_kmh,speed_m_s\n0,0,0\n1,5,1\n", "cycle.csv:1: columns speed_kmh and speed_m_s");
  expect_error("time_s,time_s,speed_kmh\n0,0,0\n1,1,5\n", "cycle.csv:1: columns time_s and time_s");
  expect_error("time_s,speed_kmh,steering_wheel_rad,steering_wheel_deg\n0,0,0,0\n1,5,0,0\n",
               "cycle.csv:1: columns steering_wheel_rad and steering_wheel_deg");
}

TEST(DriveCycleCsv, AnEmptyFileSaysTheHeaderIsMissing) {
  expect_error("", "cycle.csv: no header line");
  expect_error("# only a comment\n\n", "cycle.csv: no header line");
}

TEST(DriveCycleCsv, UnitsComeFromTheHeader) {
  const Maneuver m = parse_drive_cycle_csv("# comment\ntime_s,speed_m_s,steering_wheel_deg\n0,1,0\n10,2,90\n", "c.csv");
  EXPECT_DOUBLE_EQ(m.speed_m_s.value(5.0), 1.5);
  EXPECT_NEAR(m.steering_wheel_rad.value(10.0), 1.5707963267948966, 1e-12);
  EXPECT_DOUBLE_EQ(m.initial_speed_m_s, 1.0);
}

}  // namespace
}  // namespace ev4wd

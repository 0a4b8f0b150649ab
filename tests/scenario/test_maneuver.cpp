// Maneuvers as data: the NEDC trace, built-ins, and drive-cycle CSV validation.
#include <gtest/gtest.h>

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
  EXPECT_DOUBLE_EQ(seed000.path->y_m(seed000.path->x_start_m + seed000.path->length_m), 3.5);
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
  try {
    (void)parse_drive_cycle_csv(csv, "cycle.csv");
    FAIL() << "accepted: " << csv;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cycle.csv"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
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

TEST(DriveCycleCsv, UnitsComeFromTheHeader) {
  const Maneuver m = parse_drive_cycle_csv("# comment\ntime_s,speed_m_s,steering_wheel_deg\n0,1,0\n10,2,90\n", "c.csv");
  EXPECT_DOUBLE_EQ(m.speed_m_s.value(5.0), 1.5);
  EXPECT_NEAR(m.steering_wheel_rad.value(10.0), 1.5707963267948966, 1e-12);
  EXPECT_DOUBLE_EQ(m.initial_speed_m_s, 1.0);
}

}  // namespace
}  // namespace ev4wd

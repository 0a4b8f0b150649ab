// The ISO 3888-1 double lane change driven inside its cone lanes (dlc-80-*): the course's gates for vehicle-b's
// width, the driver (pure pursuit, 0.5 s preview) inside them at 80 km/h on mu 0.85 for every seed 001 strategy,
// and the speed at which it no longer is on mu 0.45.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"

namespace ev4wd {
namespace {

// vehicle-b's parameters give the track, not the body width: the footprint is taken as the track plus one tire
// section width (0.205 m, assumed), from the rear axle to the front axle (overhangs not modelled).
constexpr double kTireSectionWidthM = 0.205;

double vehicle_width_m(const VehicleParams& v) {
  return v.track_m + kTireSectionWidthM;
}

/// The dlc-80 course at another speed (entered after 2 s at that speed, 2.8 s after the course's end).
Maneuver dlc_at(double mu, double speed_kmh) {
  Maneuver m = load_maneuver(mu > 0.6 ? "dlc-80-high-mu" : "dlc-80-low-mu");
  const double v = speed_kmh / 3.6;
  const double x0 = 2.0 * v;
  m.name = "dlc-at-speed";
  m.initial_speed_m_s = v;
  m.speed_m_s = PiecewiseLinear({0.0}, {v});
  m.path->transitions[0].x_start_m = x0 + 15.0;
  m.path->transitions[1].x_start_m = x0 + 70.0;
  m.duration_s = (x0 + 110.0) / v + 2.8;
  return m;
}

/// The largest excess of the footprint over the cone lanes during a run (negative: the smallest margin).
double max_excess_m(const Maneuver& m, const std::string& strategy, double* balance = nullptr) {
  SimConfig c;
  c.maneuver = m;
  c.vehicle = vehicle_preset(m.default_vehicle);
  c.vehicle_source = m.default_vehicle;
  c.strategy = strategy;
  Simulation sim(c);
  const double x0 = m.path->transitions[0].x_start_m - 15.0;
  const auto lanes = iso3888_1_cone_lanes(x0, vehicle_width_m(c.vehicle));
  double worst = -INFINITY;
  sim.run([&](const StepRecord& r) {
    worst = std::max(worst, cone_lane_excess_m(lanes, r.x_m, r.y_m, r.yaw_rad, c.vehicle.lf_m, c.vehicle.lr_m,
                                               vehicle_width_m(c.vehicle)));
  });
  if (balance != nullptr) *balance = sim.ledger().energy().balance_rel_error();
  return worst;
}

TEST(DoubleLaneChange, ConeLanesAreIso3888_1ForTheVehicleWidth) {
  const double w = 1.88;
  const auto lanes = iso3888_1_cone_lanes(44.0, w);
  ASSERT_EQ(lanes.size(), 3U);
  EXPECT_DOUBLE_EQ(lanes[0].x_start_m, 44.0);
  EXPECT_DOUBLE_EQ(lanes[0].x_end_m, 59.0);
  EXPECT_DOUBLE_EQ(lanes[0].width_m, 1.1 * w + 0.25);
  EXPECT_DOUBLE_EQ(lanes[1].x_start_m, 89.0);
  EXPECT_DOUBLE_EQ(lanes[1].x_end_m, 114.0);
  EXPECT_DOUBLE_EQ(lanes[1].centre_y_m, 3.5);
  EXPECT_DOUBLE_EQ(lanes[1].width_m, 1.2 * w + 0.25);
  EXPECT_DOUBLE_EQ(lanes[2].x_start_m, 139.0);
  EXPECT_DOUBLE_EQ(lanes[2].x_end_m, 154.0);
  EXPECT_DOUBLE_EQ(lanes[2].width_m, 1.3 * w + 0.25);
  // A footprint on the centre line is inside by the half-width difference; shifted or turned, it leaves.
  EXPECT_NEAR(cone_lane_excess_m(lanes, 50.0, 0.0, 0.0, 1.0, 1.9, w), -0.5 * (0.1 * w + 0.25), 1e-12);
  EXPECT_NEAR(cone_lane_excess_m(lanes, 50.0, 0.3, 0.0, 1.0, 1.9, w), 0.3 - 0.5 * (0.1 * w + 0.25), 1e-12);
  EXPECT_GT(cone_lane_excess_m(lanes, 100.0, 3.5, 0.2, 1.0, 1.9, w), 0.0);
  EXPECT_EQ(cone_lane_excess_m(lanes, 75.0, 1.7, 0.0, 1.0, 1.9, w), -INFINITY);  // section 2: no cones
  // The built-in course's centre line lies in the middle of the cone lanes.
  const Maneuver m = load_maneuver("dlc-80-high-mu");
  const double x0 = 2.0 * 80.0 / 3.6;
  for (const ConeLane& l : iso3888_1_cone_lanes(x0, w)) {
    for (double x = l.x_start_m; x <= l.x_end_m; x += 0.5) {
      EXPECT_NEAR(m.path->y_m(x), l.centre_y_m, 1e-9) << x;
    }
  }
}

TEST(DoubleLaneChange, IsDrivenInsideTheConesAt80KmhOnHighMu) {
  // With the 0.8 s preview of seed 001's lane change the path left the lanes by 0.05 / 0.14 / 0.23 m.
  for (const char* strategy : {"twuo", "mpca-slip", "even"}) {
    double balance = 1.0;
    const double excess = max_excess_m(load_maneuver("dlc-80-high-mu"), strategy, &balance);
    std::printf("dlc-80-high-mu %s: footprint margin to the cones %.3f m\n", strategy, -excess);
    EXPECT_LT(excess, 0.0) << strategy;
    EXPECT_LT(balance, 0.005) << strategy;
  }
}

TEST(DoubleLaneChange, LowMuSpeedAtWhichTheDriverLeavesTheCones) {
  // On mu 0.45 the same driver stays inside up to a speed and then leaves the lanes; that speed is the result
  // (measured 84 km/h: 82 inside, 84 outside; docs/results-seed001.md). The test asserts the shape: inside at
  // 80 km/h (dlc-80-low-mu), outside before 90 km/h, and once outside, outside at every higher speed tried.
  double first_out = NAN;
  bool monotone = true;
  for (double v = 76.0; v <= 90.0; v += 2.0) {
    const double excess = max_excess_m(dlc_at(0.45, v), "twuo");
    std::printf("mu 0.45, %.0f km/h: excess %.3f m\n", v, excess);
    if (v == 80.0) {
      EXPECT_LT(excess, 0.0);
    }
    if (excess > 0.0 && std::isnan(first_out)) first_out = v;
    if (excess <= 0.0 && !std::isnan(first_out)) monotone = false;
  }
  RecordProperty("mu045_first_speed_outside_kmh", std::to_string(first_out));
  std::printf("mu 0.45: first speed outside the cones %.0f km/h\n", first_out);
  EXPECT_FALSE(std::isnan(first_out));
  EXPECT_GT(first_out, 80.0);
  EXPECT_TRUE(monotone);
}

}  // namespace
}  // namespace ev4wd

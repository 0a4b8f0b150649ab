// The ISO 3888-1 double lane change's cone lanes, and how far a vehicle's footprint is outside them.
#include "scenario/maneuver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace ev4wd {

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

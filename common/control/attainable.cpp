#include "control/attainable.hpp"

#include <algorithm>

#include "seed001/demand_limit.hpp"

namespace ev4wd {

AttainableDemand attainable_demand(double wheel_radius_m, double track_m, double fx_n, double mz_nm,
                                   const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive) {
  // Eq. 7 and seed 001's eqs. 22 / 25 are the same geometry: T_tot = R Fx is the sum of the side sums and the yaw
  // moment their difference, so the one clamp (yaw moment first) serves both papers.
  PerWheel<double> lo{};
  PerWheel<double> hi{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (alive[w]) {  // a lost wheel's box is {0}
      lo[w] = std::min(limits[w].min_nm, limits[w].max_nm);
      hi[w] = std::max(limits[w].min_nm, limits[w].max_nm);
    }
  }
  const seed001::LimitedDemand d = seed001::limit_demand_yaw_first(fx_n * wheel_radius_m, mz_nm, lo, hi, wheel_radius_m,
                                                                   track_m, kAttainableToleranceNm);
  AttainableDemand a;
  a.saturated = d.limited;
  a.fx_n = d.limited ? d.total_torque_nm / wheel_radius_m : fx_n;
  a.mz_nm = d.yaw_moment_nm;
  return a;
}

}  // namespace ev4wd

#include "control/attainable.hpp"

#include <algorithm>
#include <cmath>

namespace ev4wd {

AttainableDemand attainable_demand(double wheel_radius_m, double track_m, double fx_n, double mz_nm,
                                   const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive) {
  const double inv_r = 1.0 / wheel_radius_m;
  const double k = track_m / (2.0 * wheel_radius_m);
  double l_min = 0.0;
  double l_max = 0.0;
  double r_min = 0.0;
  double r_max = 0.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (!alive[w]) {
      continue;
    }
    const bool left = is_left(w);  // -k in eq. 7's Mz row
    (left ? l_min : r_min) += std::min(limits[w].min_nm, limits[w].max_nm);
    (left ? l_max : r_max) += std::max(limits[w].min_nm, limits[w].max_nm);
  }
  AttainableDemand a;
  a.mz_min_nm = k * (r_min - l_max);
  a.mz_max_nm = k * (r_max - l_min);
  a.mz_nm = std::clamp(mz_nm, a.mz_min_nm, a.mz_max_nm);
  const double diff = a.mz_nm / k;  // R - L
  const double lo = std::max(l_min, r_min - diff);
  const double hi = std::max(lo, std::min(l_max, r_max - diff));
  a.fx_min_n = (2.0 * lo + diff) * inv_r;
  a.fx_max_n = (2.0 * hi + diff) * inv_r;
  a.fx_n = std::clamp(fx_n, a.fx_min_n, a.fx_max_n);
  const auto beyond = [](double demand, double attained) {
    return std::abs(demand - attained) > 1e-6 + 1e-9 * std::abs(demand);
  };
  a.saturated = beyond(fx_n, a.fx_n) || beyond(mz_nm, a.mz_nm);
  if (!a.saturated) {
    a.fx_n = fx_n;
    a.mz_nm = mz_nm;
  }
  return a;
}

}  // namespace ev4wd

// What four wheel torques inside their boxes can give of a (T_tot, dM) demand, the yaw moment first.
//
// With T_tot = R Fx and the sides' torque sums S_L = T_FL + T_RL, S_R = T_FR + T_RR (seed 001 eqs. 22, 25):
//   T_tot = S_L + S_R,   dM = d_s / (2 R) (S_R - S_L),
// so the demand is reachable exactly when each side's sum lies in the sum of its two wheels' boxes:
//   S_L* = T_tot / 2 - R dM / d_s in [lo_FL + lo_RL, hi_FL + hi_RL], and likewise S_R* (eq. 27 non-empty).
// When it is not, the reachable demand closest to it is chosen in the priority of the allocator's degraded mode
// (Mz before Fx): the side difference D = S_R - S_L (the yaw moment) is clamped to what the boxes allow, then the
// sum S = S_L + S_R (the total force) to what is left with that D. Both are one-dimensional clamps, so the result
// is exact, reachable, and equals the demand whenever the demand is reachable.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/types.hpp"

namespace ev4wd::seed001 {

struct LimitedDemand {
  double total_torque_nm = 0.0;  ///< reachable T_tot
  double yaw_moment_nm = 0.0;    ///< reachable dM
  bool limited = false;          ///< the demand was not reachable (the values above differ from it)
};

/// Boxes per wheel (FL, FR, RL, RR), lo <= 0 <= hi; R = wheel radius, d_s = track. tol_nm: how far (in side-sum
/// torque) the demand may lie outside before it counts as limited.
inline LimitedDemand limit_demand_yaw_first(double total_torque_nm, double yaw_moment_nm, const PerWheel<double>& lo,
                                            const PerWheel<double>& hi, double wheel_radius_m, double track_m,
                                            double tol_nm = 1e-9) {
  const double al = lo[0] + lo[2];  // left side: FL + RL
  const double bl = hi[0] + hi[2];
  const double ar = lo[1] + lo[3];  // right side: FR + RR
  const double br = hi[1] + hi[3];
  const double k = 2.0 * wheel_radius_m / track_m;  // D = S_R - S_L = k dM
  const double d_star = k * yaw_moment_nm;
  const double d = std::clamp(d_star, ar - bl, br - al);
  // With D fixed: S_L = (S - D) / 2 in [al, bl] and S_R = (S + D) / 2 in [ar, br].
  const double s_lo = std::max(2.0 * al + d, 2.0 * ar - d);
  const double s_hi = std::min(2.0 * bl + d, 2.0 * br - d);
  const double s = std::clamp(total_torque_nm, s_lo, std::max(s_lo, s_hi));
  LimitedDemand out;
  out.limited = std::abs(d - d_star) > tol_nm || std::abs(s - total_torque_nm) > tol_nm;
  out.total_torque_nm = out.limited ? s : total_torque_nm;
  out.yaw_moment_nm = out.limited ? d / k : yaw_moment_nm;
  return out;
}

/// Eq. 27 for one side: the interval of the front torque T_f that keeps T_r = offset - T_f in its box.
struct SideBox {
  double lo = 0.0;
  double hi = 0.0;
};
inline SideBox side_box(double lo_front, double hi_front, double lo_rear, double hi_rear, double offset_nm) {
  return SideBox{std::max(lo_front, offset_nm - hi_rear), std::min(hi_front, offset_nm - lo_rear)};
}

}  // namespace ev4wd::seed001

// The part of a demand the wheels can give: a demand outside the attainable set (effectiveness/attainable_set.hpp) is
// cut to it by the degraded-mode policy, the yaw moment first by default (a vehicle that keeps its line and loses
// speed is the safe one). One rule for every allocation strategy (the shared guard AllocationStrategy::allocate),
// for the strategies that cut to a stricter box of their own (seed 001's twuo and mpca-slip at the friction limit,
// eq. 24) and for the energy bound's saturated blocks (optref/bound.hpp). Pure, no allocation, never throws (but
// parse_degraded_policy).
//
// With T_tot = R Fx and the side sums (seed 001 eqs. 22, 25): T_tot = S_L + S_R, dM = d / (2R) (S_R - S_L), the
// demand is reachable exactly when each side's sum lies in the sum of its two wheels' boxes (eq. 27 non-empty):
//   S_L* = T_tot / 2 - R dM / d in [a_L, b_L], and likewise S_R*.
// When it is not, yaw moment first: the side difference D = S_R - S_L (the yaw moment) is clamped to what the boxes
// allow, then the sum S = S_L + S_R (the total force) to what is left with that D. Both are one-dimensional clamps,
// so the result is exact, reachable, and equals the demand whenever the demand is reachable.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "core/types.hpp"
#include "effectiveness/attainable_set.hpp"
#include "model/pmsm.hpp"

namespace ev4wd {

/// A demand in seed 001's variables, cut to the boxes.
struct LimitedDemand {
  double total_torque_nm = 0.0;  ///< reachable T_tot
  double yaw_moment_nm = 0.0;    ///< reachable dM
  bool limited = false;          ///< the demand was not reachable (the values above differ from it)
};

/// Yaw moment first over side-sum rectangle `b`; R = wheel radius, d = track. tol_nm: how far (in side-sum torque)
/// the demand may lie outside before it counts as limited.
[[nodiscard]] inline LimitedDemand limit_demand_yaw_first(double total_torque_nm, double yaw_moment_nm,
                                                          const SideSums& b, double wheel_radius_m, double track_m,
                                                          double tol_nm = 1e-9) {
  const double al = b.left_min_nm;  // left side: FL + RL
  const double bl = b.left_max_nm;
  const double ar = b.right_min_nm;  // right side: FR + RR
  const double br = b.right_max_nm;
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

/// The same over boxes per wheel (FL, FR, RL, RR), lo <= 0 <= hi.
[[nodiscard]] inline LimitedDemand limit_demand_yaw_first(double total_torque_nm, double yaw_moment_nm,
                                                          const PerWheel<double>& lo, const PerWheel<double>& hi,
                                                          double wheel_radius_m, double track_m, double tol_nm = 1e-9) {
  return limit_demand_yaw_first(total_torque_nm, yaw_moment_nm, side_sums(lo, hi), wheel_radius_m, track_m, tol_nm);
}

/// Seed 001 eq. 27 for one side: the interval of the front torque T_f that keeps T_r = offset - T_f in its box.
struct SideBox {
  double lo = 0.0;
  double hi = 0.0;
};
[[nodiscard]] inline SideBox side_box(double lo_front, double hi_front, double lo_rear, double hi_rear,
                                      double offset_nm) {
  return SideBox{std::max(lo_front, offset_nm - hi_rear), std::min(hi_front, offset_nm - lo_rear)};
}

/// The part of a demand the alive wheels can give.
struct AttainableDemand {
  double fx_n = 0.0;
  double mz_nm = 0.0;
  bool saturated = false;  ///< the demand was outside the attainable set (beyond kAttainableToleranceNm)
};

/// Which part of a demand the wheels cannot meet together is given up first (the allocator's degraded-mode policy,
/// ev4wd-allocator --degraded-policy; docs/faults.md):
///   kMzFirst: the yaw moment first, Fx with what is left (default: the vehicle keeps its line and loses speed);
///   kFxFirst: the total force first, Mz with what is left;
///   kProportional: both scaled by one factor, the largest that the wheels can give (the demand's direction kept).
enum class DegradedPolicy : unsigned char { kMzFirst = 0, kFxFirst = 1, kProportional = 2 };

/// "mz-first", "fx-first", "proportional"; parse_degraded_policy throws std::invalid_argument naming the text.
[[nodiscard]] const char* degraded_policy_name(DegradedPolicy p);
[[nodiscard]] DegradedPolicy parse_degraded_policy(const std::string& text);

/// How far, in side-sum torque, a demand may lie outside the attainable set before it counts as saturated.
inline constexpr double kAttainableToleranceNm = 1e-6;

/// The demand cut to `set` by `policy`. Mz first: Mz clamped into its range, then Fx into its range at that Mz
/// (limit_demand_yaw_first). A demand inside the set is returned unchanged, bit for bit, by every policy.
[[nodiscard]] AttainableDemand cut_to_attainable(const AttainableSet& set, double fx_n, double mz_nm,
                                                 DegradedPolicy policy = DegradedPolicy::kMzFirst);

/// The same over the set of the alive wheels' torque limits (AttainableSet::of_limits; a lost wheel gives nothing).
[[nodiscard]] AttainableDemand attainable_demand(double wheel_radius_m, double track_m, double fx_n, double mz_nm,
                                                 const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive,
                                                 DegradedPolicy policy = DegradedPolicy::kMzFirst);

}  // namespace ev4wd

#include "effectiveness/demand_cut.hpp"

#include <array>
#include <optional>
#include <stdexcept>

#include "core/names.hpp"

namespace ev4wd {

namespace {

constexpr std::array<NamedValue<DegradedPolicy>, 3> kPolicies{{{DegradedPolicy::kMzFirst, "mz-first"},
                                                               {DegradedPolicy::kFxFirst, "fx-first"},
                                                               {DegradedPolicy::kProportional, "proportional"}}};

}  // namespace

const char* degraded_policy_name(DegradedPolicy p) {
  return name_of(kPolicies, p, "mz-first").data();  // the table's names are literals: NUL-terminated
}

DegradedPolicy parse_degraded_policy(const std::string& text) {
  if (const std::optional<DegradedPolicy> p = parse_name(kPolicies, text)) {
    return *p;
  }
  throw std::invalid_argument("degraded-mode policy '" + text + "': expected mz-first, fx-first or proportional");
}

namespace {

// The other two policies on the same geometry as limit_demand_yaw_first: side sums S_L in [al, bl], S_R in
// [ar, br]; total S = S_L + S_R (= R Fx), difference D = S_R - S_L (= k Mz, k = 2R / d).

/// Fx first: S clamped to [al + ar, bl + br], then D to what is left with that S.
void total_first(const SideSums& b, double s_star, double d_star, double& s, double& d) {
  const double al = b.left_min_nm;
  const double bl = b.left_max_nm;
  const double ar = b.right_min_nm;
  const double br = b.right_max_nm;
  s = std::clamp(s_star, al + ar, std::max(al + ar, bl + br));
  // S_L = (S - D) / 2 in [al, bl] and S_R = (S + D) / 2 in [ar, br]
  const double d_lo = std::max(s - 2.0 * bl, 2.0 * ar - s);
  const double d_hi = std::min(s - 2.0 * al, 2.0 * br - s);
  d = std::clamp(d_star, d_lo, std::max(d_lo, d_hi));
}

/// Proportional: the largest lambda in [0, 1] with lambda (S_L*, S_R*) in the boxes (which hold 0: lo <= 0 <= hi).
void proportional(const SideSums& b, double s_star, double d_star, double& s, double& d) {
  const double sl = 0.5 * (s_star - d_star);
  const double sr = 0.5 * (s_star + d_star);
  double lambda = 1.0;
  auto cap = [&lambda](double v, double lo, double hi) {
    if (v > hi && v > 0.0) {
      lambda = std::min(lambda, std::max(0.0, hi) / v);
    } else if (v < lo && v < 0.0) {
      lambda = std::min(lambda, std::min(0.0, lo) / v);
    }
  };
  cap(sl, b.left_min_nm, b.left_max_nm);
  cap(sr, b.right_min_nm, b.right_max_nm);
  s = lambda * s_star;
  d = lambda * d_star;
}

}  // namespace

AttainableDemand cut_to_attainable(const AttainableSet& set, double fx_n, double mz_nm, DegradedPolicy policy) {
  const double r = set.wheel_radius_m;
  const LimitedDemand d = limit_demand_yaw_first(fx_n * r, mz_nm, set.sides, r, set.track_m, kAttainableToleranceNm);
  AttainableDemand a;
  a.saturated = d.limited;
  a.fx_n = d.limited ? d.total_torque_nm / r : fx_n;
  a.mz_nm = d.yaw_moment_nm;
  if (!d.limited || policy == DegradedPolicy::kMzFirst) {
    return a;  // inside the set every policy returns the demand, bit for bit
  }
  const double k = 2.0 * r / set.track_m;
  double s = 0.0;
  double dd = 0.0;
  if (policy == DegradedPolicy::kFxFirst) {
    total_first(set.sides, fx_n * r, k * mz_nm, s, dd);
  } else {
    proportional(set.sides, fx_n * r, k * mz_nm, s, dd);
  }
  a.fx_n = s / r;
  a.mz_nm = dd / k;
  return a;
}

AttainableDemand attainable_demand(double wheel_radius_m, double track_m, double fx_n, double mz_nm,
                                   const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive,
                                   DegradedPolicy policy) {
  return cut_to_attainable(AttainableSet::of_limits(wheel_radius_m, track_m, limits, alive), fx_n, mz_nm, policy);
}

}  // namespace ev4wd

// What the four wheels can give together: the set of (Fx, Mz) that torques inside the wheels' boxes make through
// seed 000 eq. 7. With the side sums S_L = T_FL + T_RL and S_R = T_FR + T_RR,
//   R Fx = S_L + S_R,   Mz = d / (2R) (S_R - S_L)   (seed 001 eqs. 22, 25 with T_tot = R Fx),
// so the set is the parallelogram image of the rectangle [a_L, b_L] x [a_R, b_R] of side sums, each side's interval
// the sum of its two wheels' boxes (a lost wheel's box is {0}). Header only, pure, no allocation.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "core/types.hpp"
#include "model/pmsm.hpp"

namespace ev4wd {

/// The rectangle of side sums: S_L in [left_min_nm, left_max_nm], S_R in [right_min_nm, right_max_nm].
struct SideSums {
  double left_min_nm = 0.0;
  double left_max_nm = 0.0;
  double right_min_nm = 0.0;
  double right_max_nm = 0.0;
};

/// Side sums of per-wheel boxes lo <= hi (wheels FL, FR, RL, RR).
[[nodiscard]] inline SideSums side_sums(const PerWheel<double>& lo, const PerWheel<double>& hi) {
  return SideSums{lo[0] + lo[2], hi[0] + hi[2], lo[1] + lo[3], hi[1] + hi[3]};
}

/// The wheels' boxes of torque limits: [min(min, max), max(min, max)] for an alive wheel, {0} for a lost one.
inline void torque_boxes(const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive, PerWheel<double>& lo,
                         PerWheel<double>& hi) {
  for (std::size_t w = 0; w < kWheels; ++w) {
    lo[w] = 0.0;
    hi[w] = 0.0;
    if (alive[w]) {
      lo[w] = std::min(limits[w].min_nm, limits[w].max_nm);
      hi[w] = std::max(limits[w].min_nm, limits[w].max_nm);
    }
  }
}

/// A point of the (Fx, Mz) plane.
struct ForceMoment {
  double fx_n = 0.0;
  double mz_nm = 0.0;
};

/// The attainable set of eq. 7 over side-sum rectangle `sides`.
struct AttainableSet {
  SideSums sides;
  double wheel_radius_m = 0.0;
  double track_m = 0.0;

  /// The set of the drives' torque limits over the alive wheels.
  [[nodiscard]] static AttainableSet of_limits(double wheel_radius_m, double track_m,
                                               const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive) {
    PerWheel<double> lo{};
    PerWheel<double> hi{};
    torque_boxes(limits, alive, lo, hi);
    return AttainableSet{side_sums(lo, hi), wheel_radius_m, track_m};
  }

  /// The image of side sums (S_L, S_R).
  [[nodiscard]] ForceMoment at(double left_nm, double right_nm) const {
    return ForceMoment{(left_nm + right_nm) / wheel_radius_m, (right_nm - left_nm) * track_m / (2.0 * wheel_radius_m)};
  }

  /// The parallelogram's corners, counter-clockwise in (S_L, S_R): (a_L, a_R), (b_L, a_R), (b_L, b_R), (a_L, b_R).
  /// The first and third are the least and most force (at Mz = its value there), the second and fourth the least
  /// and most yaw moment.
  [[nodiscard]] std::array<ForceMoment, 4> corners() const {
    return {at(sides.left_min_nm, sides.right_min_nm), at(sides.left_max_nm, sides.right_min_nm),
            at(sides.left_max_nm, sides.right_max_nm), at(sides.left_min_nm, sides.right_max_nm)};
  }

  /// Whether (fx, mz) is in the set, to tol_nm in side-sum torque.
  [[nodiscard]] bool contains(double fx_n, double mz_nm, double tol_nm = 1e-9) const {
    const double s = fx_n * wheel_radius_m;                   // S_L + S_R
    const double d = 2.0 * wheel_radius_m / track_m * mz_nm;  // S_R - S_L
    const double left = 0.5 * (s - d);
    const double right = 0.5 * (s + d);
    return left >= sides.left_min_nm - tol_nm && left <= sides.left_max_nm + tol_nm &&
           right >= sides.right_min_nm - tol_nm && right <= sides.right_max_nm + tol_nm;
  }
};

}  // namespace ev4wd

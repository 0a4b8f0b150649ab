// The wheel effectiveness model, kept apart from the strategies (PX4 style): which total force and yaw moment the
// four wheel torques make, the torque limits, and the lost wheels masked out.
#pragma once

#include <Eigen/Core>

#include "alloc/strategy.hpp"

namespace ev4wd {

/// Seed 000 eq. 7: [sum Fx; Mz] = B T, B = [1/R 1/R 1/R 1/R; -d/2R d/2R -d/2R d/2R].
class WheelEffectiveness {
 public:
  using Matrix = Eigen::Matrix<double, 2, 4>;
  WheelEffectiveness(double wheel_radius_m, double track_m);
  [[nodiscard]] const Matrix& matrix() const { return b_; }
  [[nodiscard]] Eigen::Vector2d apply(const PerWheel<double>& torque_nm) const;

 private:
  Matrix b_;
};

struct SplitResult {
  PerWheel<double> torque_nm{};
  PerWheel<bool> saturated{};
  double fx_unallocated_n = 0.0;
  double mz_unallocated_nm = 0.0;
};

/// Minimum-norm torques for (Fx, Mz) over the alive wheels, clipped to each wheel's limits, with the residual
/// redistributed over the wheels that are not yet saturated (up to three passes). With all four wheels alive and
/// no limit active this is the equal split plus the left-right difference for Mz.
SplitResult redistributed_pseudo_inverse(const WheelEffectiveness& eff, double fx_n, double mz_nm,
                                         const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive);

}  // namespace ev4wd

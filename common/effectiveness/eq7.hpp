// Seed 000 eq. 7: the total longitudinal force and yaw moment that the four wheel torques make,
//   [sum Fx; Mz] = B T,   B = [1/R 1/R 1/R 1/R; -d/2R d/2R -d/2R d/2R]   (wheels FL, FR, RL, RR; left -, right +),
// kept apart from the strategies (PX4 style). Seed 001's eqs. 22 / 25 are the same geometry written with the total
// torque T_tot = R Fx. Header only; every function is the one expression each user used to write by hand.
#pragma once

#include <Eigen/Core>

#include "core/types.hpp"

namespace ev4wd {

/// Eq. 7's yaw moment per unit of wheel torque, k = d / (2R) (N m of Mz per N m of torque, sign left -, right +).
[[nodiscard]] inline double eq7_yaw_arm(double wheel_radius_m, double track_m) {
  return track_m / (2.0 * wheel_radius_m);
}

/// Eq. 7's sign of a wheel's torque in Mz: -1 on the left (FL, RL), +1 on the right (FR, RR).
[[nodiscard]] inline double eq7_side_sign(std::size_t wheel) {
  return is_left(wheel) ? -1.0 : 1.0;
}

/// One wheel's column of eq. 7: its longitudinal force Fx_w = T_w / R.
[[nodiscard]] inline double eq7_wheel_fx_n(double torque_nm, double wheel_radius_m) {
  return torque_nm / wheel_radius_m;
}

/// One wheel's column of eq. 7: its yaw moment Mz_w = -+ d / (2R) T_w (left -, right +).
[[nodiscard]] inline double eq7_wheel_mz_nm(std::size_t wheel, double torque_nm, double wheel_radius_m,
                                            double track_m) {
  return eq7_side_sign(wheel) * 0.5 * track_m / wheel_radius_m * torque_nm;
}

/// Eq. 7 as a matrix, B (2 x 4).
class WheelEffectiveness {
 public:
  using Matrix = Eigen::Matrix<double, 2, 4>;
  WheelEffectiveness(double wheel_radius_m, double track_m) {
    const double r = wheel_radius_m;
    const double k = eq7_yaw_arm(wheel_radius_m, track_m);
    b_ << 1.0 / r, 1.0 / r, 1.0 / r, 1.0 / r, -k, k, -k, k;
  }
  [[nodiscard]] const Matrix& matrix() const { return b_; }
  /// [sum Fx; Mz] of four wheel torques.
  [[nodiscard]] Eigen::Vector2d apply(const PerWheel<double>& torque_nm) const {
    const Eigen::Vector4d t(torque_nm[0], torque_nm[1], torque_nm[2], torque_nm[3]);
    return b_ * t;
  }

 private:
  Matrix b_;
};

}  // namespace ev4wd

#include "alloc/pseudo_inverse.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace ev4wd {

SplitResult redistributed_pseudo_inverse(const WheelEffectiveness& eff, double fx_n, double mz_nm,
                                         const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive) {
  SplitResult out;
  const Eigen::Vector2d demand(fx_n, mz_nm);
  // Scale rows so force (N) and moment (N m) weigh alike in the least-squares sense of the residual.
  Eigen::Vector4d t = Eigen::Vector4d::Zero();
  PerWheel<bool> free = alive;
  for (int pass = 0; pass < 3; ++pass) {
    const Eigen::Vector2d residual = demand - eff.matrix() * t;
    Eigen::Matrix<double, 2, 4> b = eff.matrix();
    int n_free = 0;
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (!free[w]) {
        b.col(static_cast<Eigen::Index>(w)).setZero();
      } else {
        ++n_free;
      }
    }
    if (n_free == 0 || residual.norm() < 1e-9) {
      break;
    }
    // Minimum-norm solution through the (regularised) normal equations of the 2 x 2 system.
    const Eigen::Matrix2d bbt = b * b.transpose() + 1e-12 * Eigen::Matrix2d::Identity();
    const Eigen::Vector4d dt = b.transpose() * bbt.ldlt().solve(residual);
    t += dt;
    bool clipped = false;
    for (std::size_t w = 0; w < kWheels; ++w) {
      const auto i = static_cast<Eigen::Index>(w);
      if (!alive[w]) {
        t(i) = 0.0;
        continue;
      }
      if (t(i) > limits[w].max_nm) {
        t(i) = limits[w].max_nm;
        out.saturated[w] = true;
        free[w] = false;
        clipped = true;
      } else if (t(i) < limits[w].min_nm) {
        t(i) = limits[w].min_nm;
        out.saturated[w] = true;
        free[w] = false;
        clipped = true;
      }
    }
    if (!clipped) {
      break;
    }
  }
  for (std::size_t w = 0; w < kWheels; ++w) {
    out.torque_nm[w] = t(static_cast<Eigen::Index>(w));
  }
  const Eigen::Vector2d achieved = eff.matrix() * t;
  out.fx_unallocated_n = demand(0) - achieved(0);
  out.mz_unallocated_nm = demand(1) - achieved(1);
  return out;
}

}  // namespace ev4wd

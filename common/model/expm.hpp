// Matrix exponential for small fixed-size matrices: scaling and squaring with a Taylor series.
// No heap allocation (fixed-size Eigen types only), so it may run inside the 1 kHz loop.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace ev4wd {

/// exp(M) for a fixed-size square matrix. The argument is scaled by 2^-s until its infinity norm is at most 1/4,
/// the Taylor series is summed to order 12 (truncation < 1e-17 relative at that norm), then squared s times.
template <int N>
Eigen::Matrix<double, N, N> expm(const Eigen::Matrix<double, N, N>& m) {
  static_assert(N > 0, "expm needs a fixed size");
  using Mat = Eigen::Matrix<double, N, N>;
  const double norm = m.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.25) {
    squarings = static_cast<int>(std::ceil(std::log2(norm / 0.25)));
  }
  const Mat a = m * std::ldexp(1.0, -squarings);
  Mat term = Mat::Identity();
  Mat sum = Mat::Identity();
  for (int k = 1; k <= 12; ++k) {
    term = (term * a) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) {
    sum = (sum * sum).eval();
  }
  return sum;
}

/// Zero-order-hold discretisation of x' = F x + G u over Ts (exact for constant u):
/// A = exp(F Ts), B = int_0^Ts exp(F s) ds G, through the augmented exponential exp([[F, G], [0, 0]] Ts).
/// Unlike B = F^-1 (A - I) G (seed 000 eq. 13) this needs no inverse and stays exact when F is singular.
template <int N, int M>
void zoh_discretise(const Eigen::Matrix<double, N, N>& f, const Eigen::Matrix<double, N, M>& g, double ts,
                    Eigen::Matrix<double, N, N>& a, Eigen::Matrix<double, N, M>& b) {
  Eigen::Matrix<double, N + M, N + M> aug = Eigen::Matrix<double, N + M, N + M>::Zero();
  aug.template topLeftCorner<N, N>() = f * ts;
  aug.template topRightCorner<N, M>() = g * ts;
  const Eigen::Matrix<double, N + M, N + M> e = expm<N + M>(aug);
  a = e.template topLeftCorner<N, N>();
  b = e.template topRightCorner<N, M>();
}

}  // namespace ev4wd

// Matrix exponential for small fixed-size matrices: scaling and squaring with a Taylor series.
// No heap allocation (fixed-size Eigen types only), so it may run inside the 1 kHz loop.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>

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
  // The top-right block of the result is linear in the input columns: scale each column down to the size of
  // F Ts before exponentiating (fewer squarings, same accuracy) and scale the result back.
  Eigen::Matrix<double, N + M, N + M> aug = Eigen::Matrix<double, N + M, N + M>::Zero();
  aug.template topLeftCorner<N, N>() = f * ts;
  const double f_norm = std::max((f * ts).cwiseAbs().rowwise().sum().maxCoeff(), 0.25);
  Eigen::Matrix<double, 1, M> scale;
  for (int j = 0; j < M; ++j) {
    const double gn = g.col(j).cwiseAbs().maxCoeff() * ts;
    scale(j) = gn > f_norm ? f_norm / gn : 1.0;
    aug.template block<N, 1>(0, N + j) = g.col(j) * (ts * scale(j));
  }
  const Eigen::Matrix<double, N + M, N + M> e = expm<N + M>(aug);
  a = e.template topLeftCorner<N, N>();
  for (int j = 0; j < M; ++j) {
    b.col(j) = e.template block<N, 1>(0, N + j) / scale(j);
  }
}

/// For a 2 x 2 system matrix F: A = exp(F Ts) and Psi = int_0^Ts exp(F s) ds, so that the ZOH input matrix of
/// any input matrix G is Psi G. The d-q models of a surface PMSM have F = -a I + w [[0, 1], [-1, 0]], which maps to
/// the complex number lambda = -a + i w: then exp(F t) ~ e^(lambda t) and Psi ~ (e^(lambda Ts) - 1) / lambda, in
/// closed form. Any other F (a salient machine, Ld != Lq) goes through the 4 x 4 augmented exponential.
inline void zoh_2x2(const Eigen::Matrix2d& f, double ts, Eigen::Matrix2d& a, Eigen::Matrix2d& psi) {
  const double scale = f.cwiseAbs().maxCoeff() + 1e-300;
  const bool rotational = std::abs(f(0, 0) - f(1, 1)) <= 1e-14 * scale && std::abs(f(0, 1) + f(1, 0)) <= 1e-14 * scale;
  const std::complex<double> lambda(f(0, 0), f(0, 1));
  if (rotational && std::abs(lambda) * ts > 1e-6) {
    const std::complex<double> e = std::exp(lambda * ts);
    const std::complex<double> p = (e - 1.0) / lambda;
    a << e.real(), e.imag(), -e.imag(), e.real();
    psi << p.real(), p.imag(), -p.imag(), p.real();
    return;
  }
  Eigen::Matrix4d aug = Eigen::Matrix4d::Zero();
  aug.topLeftCorner<2, 2>() = f * ts;
  aug.topRightCorner<2, 2>() = Eigen::Matrix2d::Identity() * ts;
  const Eigen::Matrix4d e = expm<4>(aug);
  a = e.topLeftCorner<2, 2>();
  psi = e.topRightCorner<2, 2>();
}

}  // namespace ev4wd

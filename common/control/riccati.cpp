#include "control/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <complex>

namespace ev4wd {

Eigen::Matrix2d care_residual(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, const Eigen::Matrix2d& q, double r,
                              const Eigen::Matrix2d& p) {
  return a.transpose() * p + p * a - (p * b) * (b.transpose() * p) / r + q;
}

Eigen::Matrix2d solve_lyapunov_2x2(const Eigen::Matrix2d& f, const Eigen::Matrix2d& w) {
  // Unknowns (p11, p12, p22). (F'P + PF)_ij = sum_k F_ki P_kj + P_ik F_kj.
  Eigen::Matrix3d m;
  Eigen::Vector3d rhs;
  const double f11 = f(0, 0), f12 = f(0, 1), f21 = f(1, 0), f22 = f(1, 1);
  // (1,1): 2 f11 p11 + 2 f21 p12
  m.row(0) << 2.0 * f11, 2.0 * f21, 0.0;
  // (1,2): f12 p11 + (f11 + f22) p12 + f21 p22
  m.row(1) << f12, f11 + f22, f21;
  // (2,2): 2 f12 p12 + 2 f22 p22
  m.row(2) << 0.0, 2.0 * f12, 2.0 * f22;
  rhs << -w(0, 0), -0.5 * (w(0, 1) + w(1, 0)), -w(1, 1);
  const Eigen::Vector3d x = m.partialPivLu().solve(rhs);
  Eigen::Matrix2d p;
  p << x[0], x[1], x[1], x[2];
  return p;
}

namespace {

bool hurwitz(const Eigen::Matrix2d& f) {
  return f.trace() < 0.0 && f.determinant() > 0.0;
}

double relative_residual(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, const Eigen::Matrix2d& q, double r,
                         const Eigen::Matrix2d& p) {
  const double scale = q.norm() + (a.transpose() * p + p * a).norm() + (p * b).squaredNorm() / r;
  return care_residual(a, b, q, r, p).norm() / (scale > 0.0 ? scale : 1.0);
}

}  // namespace

Care2Result solve_care_2x2(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, const Eigen::Matrix2d& q, double r,
                           int newton_polish_iterations) {
  Care2Result out;
  if (!(r > 0.0) || !a.allFinite() || !b.allFinite() || !q.allFinite()) return out;

  // Balance the problem: scale the state so the Hamiltonian's entries are comparable (yaw-rate weights of 1e7
  // against sideslip weights of 100 otherwise cost digits). x = S z, S = diag(s).
  Eigen::Vector2d s(1.0 / std::sqrt(std::max(q(0, 0), 1e-300)), 1.0 / std::sqrt(std::max(q(1, 1), 1e-300)));
  if (!(q(0, 0) > 0.0 && q(1, 1) > 0.0)) s.setOnes();
  const Eigen::Matrix2d sm = s.asDiagonal();
  const Eigen::Matrix2d sinv = s.cwiseInverse().asDiagonal();
  const Eigen::Matrix2d as = sinv * a * sm;
  const Eigen::Vector2d bs = sinv * b;
  const Eigen::Matrix2d qs = sm * q * sm;

  Eigen::Matrix4d ham;
  ham.topLeftCorner<2, 2>() = as;
  ham.topRightCorner<2, 2>() = -(bs * bs.transpose()) / r;
  ham.bottomLeftCorner<2, 2>() = -qs;
  ham.bottomRightCorner<2, 2>() = -as.transpose();
  const Eigen::EigenSolver<Eigen::Matrix4d> es(ham, true);
  if (es.info() != Eigen::Success) return out;

  Eigen::Matrix<std::complex<double>, 4, 2> stable;
  int n_stable = 0;
  for (int i = 0; i < 4; ++i) {
    if (es.eigenvalues()[i].real() < 0.0 && n_stable < 2) stable.col(n_stable++) = es.eigenvectors().col(i);
  }
  if (n_stable != 2) return out;
  const Eigen::Matrix2cd x1 = stable.topRows<2>();
  const Eigen::Matrix2cd x2 = stable.bottomRows<2>();
  if (std::abs(x1.determinant()) < 1e-14 * x1.norm() * x1.norm()) return out;
  Eigen::Matrix2d ps = (x2 * x1.inverse()).real();
  ps = 0.5 * (ps + ps.transpose()).eval();
  Eigen::Matrix2d p = sinv * ps * sinv;  // back to the original state: P = S^-1 Ps S^-1

  // Newton-Kleinman polish: K = R^-1 B'P, (A - BK)'P+ + P+(A - BK) + Q + K'RK = 0.
  for (int it = 0; it < newton_polish_iterations; ++it) {
    const Eigen::RowVector2d k = (b.transpose() * p) / r;
    const Eigen::Matrix2d f = a - b * k;
    if (!hurwitz(f)) break;
    const Eigen::Matrix2d pn = solve_lyapunov_2x2(f, q + k.transpose() * r * k);
    if (!pn.allFinite()) break;
    if (relative_residual(a, b, q, r, pn) > relative_residual(a, b, q, r, p)) break;
    p = pn;
  }

  out.p = p;
  out.k = (b.transpose() * p) / r;
  out.residual_norm = relative_residual(a, b, q, r, p);
  const Eigen::Matrix2d closed = a - b * out.k;
  out.ok = p.allFinite() && p(0, 0) >= 0.0 && p.determinant() >= -1e-12 * p.squaredNorm() && hurwitz(closed) &&
           out.residual_norm < 1e-8;
  return out;
}

}  // namespace ev4wd

// Continuous algebraic Riccati equation for two states and one input (the LQR of seed 001 eq. 14):
//   A'P + PA - P B R^-1 B' P + Q = 0,   K = R^-1 B' P,   u = -K x.
// Solved by the stable invariant subspace of the Hamiltonian [[A, -B R^-1 B'], [-Q, -A']] (eigenvectors of the
// two eigenvalues with negative real part, P = X2 X1^-1), then polished by Newton-Kleinman iterations (each a
// 2x2 Lyapunov equation solved as a 3x3 linear system). Fixed-size throughout: no heap allocation.
#pragma once

#include <Eigen/Core>

namespace ev4wd {

struct Care2Result {
  Eigen::Matrix2d p = Eigen::Matrix2d::Zero();
  Eigen::RowVector2d k = Eigen::RowVector2d::Zero();
  double residual_norm = 0.0;  ///< Frobenius norm of the ARE residual, relative to ||Q|| + ||A'P + PA||
  bool ok = false;             ///< P symmetric positive semidefinite, A - BK Hurwitz, residual small
};

/// Riccati residual A'P + PA - P B R^-1 B' P + Q.
[[nodiscard]] Eigen::Matrix2d care_residual(const Eigen::Matrix2d& a, const Eigen::Vector2d& b,
                                            const Eigen::Matrix2d& q, double r, const Eigen::Matrix2d& p);

/// Solve the 2x2 CARE. Requires r > 0, Q symmetric PSD, (A, B) stabilisable and (A, Q) detectable.
[[nodiscard]] Care2Result solve_care_2x2(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, const Eigen::Matrix2d& q,
                                         double r, int newton_polish_iterations = 2);

/// Solve the Lyapunov equation F'P + PF + W = 0 (F Hurwitz, W symmetric) for symmetric P.
[[nodiscard]] Eigen::Matrix2d solve_lyapunov_2x2(const Eigen::Matrix2d& f, const Eigen::Matrix2d& w);

}  // namespace ev4wd

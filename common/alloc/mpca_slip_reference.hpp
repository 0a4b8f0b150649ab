// The converged reference of `mpca-slip` (offline only): the same discretised MPCA problem as C/GMRES solves
// (seed 001 eqs. 19-29 with Euler prediction over Np stages, barrier included), solved to convergence by Ipopt.
//   variables U = (u~_0, ..., u~_{Np-1}), bounds the barrier's domain (eq. 27), no other constraints;
//   objective J(U) = sum_i l(x_i, u~_i) dtau (MpcaSlipProblem::stage_cost, Euler states from x0);
//   gradient dJ/dU = dtau F(U) (Cgmres::optimality_residual is the exact discrete adjoint);
//   Hessian: forward differences of the smooth part of the gradient plus the barrier's analytic Hessian (eq. 39),
//   probes kept inside the domain.
// Allocates (Ipopt): never in the control loop of the real-time strategy.
#pragma once

#include "alloc/mpca_slip.hpp"

namespace ev4wd {

struct MpcaReferenceResult {
  bool ok = false;  ///< Ipopt reported success (or an acceptable level)
  int iterations = 0;
  double objective = 0.0;
};

class MpcaIpoptReference {
 public:
  MpcaIpoptReference();
  ~MpcaIpoptReference();
  MpcaIpoptReference(const MpcaIpoptReference&) = delete;
  MpcaIpoptReference& operator=(const MpcaIpoptReference&) = delete;

  /// Solve from `u` (the warm start, strictly feasible); on return `u` holds Ipopt's solution (or, when Ipopt
  /// fails, its last iterate if finite and feasible, else the start). Never throws.
  MpcaReferenceResult solve(const MpcaCgmres& solver, double t, const MpcaSlipProblem::X& x0,
                            MpcaCgmres::Stacked& u) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ev4wd

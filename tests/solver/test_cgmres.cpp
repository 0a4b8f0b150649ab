// C/GMRES (Ohtsuka 2004; seed 001 Tables I-II) on problems with independently known optima.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "alloc_counter.hpp"
#include "solver/barrier.hpp"
#include "solver/cgmres.hpp"

namespace ev4wd {
namespace {

// ---- Linear-quadratic: double integrator, L = 0.5 (x'Qx + r u^2), phi = 0.5 x'Sx ---------------------------
struct DoubleIntegratorLq {
  static constexpr int kNx = 2;
  static constexpr int kNu = 1;
  using X = Eigen::Vector2d;
  using U = Eigen::Matrix<double, 1, 1>;
  Eigen::Matrix2d a = (Eigen::Matrix2d() << 0.0, 1.0, 0.0, 0.0).finished();
  Eigen::Vector2d b{0.0, 1.0};
  Eigen::Matrix2d q = Eigen::Vector2d(1.0, 0.1).asDiagonal();
  double r = 0.1;
  Eigen::Matrix2d s = Eigen::Matrix2d::Identity();

  X f(double, const X& x, const U& u) const { return a * x + b * u[0]; }
  X hx(double, const X& x, const U&, const X& l) const { return q * x + a.transpose() * l; }
  U hu(double, const X&, const U& u, const X& l) const { return U(r * u[0] + b.dot(l)); }
  X phix(double, const X& x) const { return s * x; }
};

constexpr int kLqN = 10;
constexpr double kLqHorizon_s = 1.0;
constexpr double kDt_s = 0.01;

// Independent reference: the finite-horizon Riccati recursion of the Euler-discretised problem; returns K_0.
Eigen::RowVector2d lq_first_gain(const DoubleIntegratorLq& p) {
  const double dtau = kLqHorizon_s / kLqN;
  const Eigen::Matrix2d ad = Eigen::Matrix2d::Identity() + p.a * dtau;
  const Eigen::Vector2d bd = p.b * dtau;
  Eigen::Matrix2d pm = p.s;
  Eigen::RowVector2d k = Eigen::RowVector2d::Zero();
  for (int i = kLqN - 1; i >= 0; --i) {
    const double denom = p.r * dtau + bd.dot(pm * bd);
    k = (bd.transpose() * pm * ad) / denom;
    pm = p.q * dtau + ad.transpose() * pm * (ad - bd * k);
  }
  return k;
}

CgmresSettings lq_settings(int kmax, double dt_s = kDt_s) {
  CgmresSettings s;
  s.horizon_s = kLqHorizon_s;
  s.zeta_1_s = 1.0 / dt_s;
  s.sample_time_s = dt_s;
  s.kmax = kmax;
  return s;
}

TEST(CgmresSettings, RejectsBadValues) {
  using Solver = Cgmres<DoubleIntegratorLq, kLqN>;
  CgmresSettings s = lq_settings(4);
  EXPECT_EQ(Solver::validate(s), CgmresError::kNone);
  s.kmax = 11;
  EXPECT_EQ(Solver::validate(s), CgmresError::kBadKmax);
  s = lq_settings(4);
  s.zeta_1_s = 0.0;
  EXPECT_EQ(Solver::validate(s), CgmresError::kBadZeta);
  s = lq_settings(4);
  s.horizon_s = -1.0;
  EXPECT_EQ(Solver::validate(s), CgmresError::kBadHorizon);
}

TEST(CgmresLq, FullHorizonNewtonMatchesRiccatiRecursion) {
  const DoubleIntegratorLq p;
  Cgmres<DoubleIntegratorLq, kLqN> solver(p, lq_settings(4));
  const Eigen::Vector2d x0(1.0, -0.5);
  const CgmresInfo info = solver.initialize_full_horizon(0.0, x0, Eigen::Matrix<double, kLqN, 1>::Zero());
  EXPECT_EQ(info.status, CgmresStatus::kOk);
  const double u_ref = -lq_first_gain(p) * x0;
  EXPECT_NEAR(solver.input()[0], u_ref, 1e-6 * std::abs(u_ref));
}

// Closed loop: after settling, C/GMRES's first input tracks the Riccati optimum for the current state.
// The error relative to the largest input of the run; it shrinks with the sample time (continuation is first
// order in dt: dF/dt = -zeta F holds to O(dt^2) per step).
void run_lq_closed_loop(int kmax, double dt_s, double tolerance_rel) {
  const DoubleIntegratorLq p;
  const Eigen::RowVector2d k0 = lq_first_gain(p);
  Cgmres<DoubleIntegratorLq, kLqN> solver(p, lq_settings(kmax, dt_s));
  Eigen::Vector2d x(1.0, 0.0);
  solver.initialize_single_stage(0.0, x, DoubleIntegratorLq::U::Zero());
  double worst_error = 0.0;
  double peak_u = 0.0;
  const int steps = static_cast<int>(std::lround(3.0 / dt_s));
  for (int step = 1; step <= steps; ++step) {
    const double u = solver.input()[0];
    x += p.f(0.0, x, DoubleIntegratorLq::U(u)) * dt_s;  // plant = the model, Euler at the sample time
    const CgmresInfo info = solver.update(step * dt_s, x);
    ASSERT_EQ(info.status, CgmresStatus::kOk);
    const double u_ref = -k0 * x;
    peak_u = std::max(peak_u, std::abs(u_ref));
    if (step * dt_s > 0.1) worst_error = std::max(worst_error, std::abs(solver.input()[0] - u_ref));
  }
  std::printf("kmax %d dt %g: worst |u - u*| / peak |u*| = %.3g\n", kmax, dt_s, worst_error / peak_u);
  EXPECT_LT(worst_error / peak_u, tolerance_rel) << "kmax " << kmax << " dt " << dt_s;
}

TEST(CgmresLq, ClosedLoopTracksRiccatiOptimumWithFullKrylovSpace) {
  run_lq_closed_loop(kLqN, 0.01, 3e-2);
  run_lq_closed_loop(kLqN, 0.001, 3e-3);
}
TEST(CgmresLq, ClosedLoopTracksRiccatiOptimumWithKmax4) {
  run_lq_closed_loop(4, 0.01, 3e-2);
  run_lq_closed_loop(4, 0.001, 3e-3);
}

// Table I step 3: the state derivative from the measured difference (x(t) - x(t - dt)) / dt instead of the model.
TEST(CgmresLq, MeasuredStateDifferenceWorksLikeTheModelDerivative) {
  const DoubleIntegratorLq p;
  const Eigen::RowVector2d k0 = lq_first_gain(p);
  Cgmres<DoubleIntegratorLq, kLqN> solver(p, lq_settings(4));
  Eigen::Vector2d x(1.0, 0.0);
  solver.initialize_full_horizon(0.0, x, Eigen::Matrix<double, kLqN, 1>::Zero());
  double worst = 0.0;
  for (int step = 1; step <= 300; ++step) {
    const Eigen::Vector2d x_prev = x;
    x += p.f(0.0, x, solver.input()) * kDt_s;
    ASSERT_EQ(solver.update(step * kDt_s, x, (x - x_prev) / kDt_s).status, CgmresStatus::kOk);
    if (step > 10) worst = std::max(worst, std::abs(solver.input()[0] - static_cast<double>(-k0 * x)));
  }
  // Peak |u*| ~ 1.5. The backward difference is the derivative half a sample late, so the lag is about twice
  // that of the model derivative (0.036 at this dt): 5 % of peak.
  std::printf("measured-difference xdot: worst |u - u*| = %.3g\n", worst);
  EXPECT_LT(worst, 0.1);
}

// Ohtsuka's rising horizon T(t) = T (1 - exp(-alpha t)): starts at zero length, where the single-stage start is
// exact, and converges to the fixed-horizon optimum.
TEST(CgmresLq, RisingHorizonStartsExactAndReachesTheFixedHorizonOptimum) {
  const DoubleIntegratorLq p;
  CgmresSettings s = lq_settings(4);
  s.horizon_rise_1_s = 5.0;
  Cgmres<DoubleIntegratorLq, kLqN> solver(p, s);
  Eigen::Vector2d x(1.0, 0.0);
  EXPECT_EQ(solver.horizon_at(0.0), 0.0);
  ASSERT_EQ(solver.initialize_single_stage(0.0, x, DoubleIntegratorLq::U::Zero()).status, CgmresStatus::kOk);
  Eigen::Matrix<double, kLqN, 1> f;
  solver.optimality_residual(0.0, x, solver.stacked_input(), f);
  EXPECT_LT(f.norm(), 1e-9);
  for (int step = 1; step <= 300; ++step) {
    x += p.f(0.0, x, solver.input()) * kDt_s;
    ASSERT_EQ(solver.update(step * kDt_s, x).status, CgmresStatus::kOk);
  }
  EXPECT_NEAR(solver.horizon_at(3.0), kLqHorizon_s, 1e-6);
  const double u_ref = -lq_first_gain(p) * x;
  EXPECT_NEAR(solver.input()[0], u_ref, 0.02 * 1.5);
}

// ---- Nonlinear: van der Pol oscillator, input boxed |u| <= 1 by the log barrier of seed 001 eq. 28-29 ------
struct VanDerPolBarrier {
  static constexpr int kNx = 2;
  static constexpr int kNu = 1;
  using X = Eigen::Vector2d;
  using U = Eigen::Matrix<double, 1, 1>;
  double u_max = 1.0;
  double rho = 1e-2;
  double q1 = 1.0, q2 = 1.0, r = 1.0, s1 = 1.0, s2 = 1.0;

  X f(double, const X& x, const U& u) const { return X(x[1], (1.0 - x[0] * x[0]) * x[1] - x[0] + u[0]); }
  X hx(double, const X& x, const U&, const X& l) const {
    return X(q1 * x[0] + l[1] * (-2.0 * x[0] * x[1] - 1.0), q2 * x[1] + l[0] + l[1] * (1.0 - x[0] * x[0]));
  }
  U hu(double, const X&, const U& u, const X& l) const {
    const BarrierTerm bt = quadratic_box_barrier(u[0], -u_max, u_max, rho);
    if (!bt.feasible) return U(std::numeric_limits<double>::quiet_NaN());
    return U(r * u[0] + l[1] + bt.gradient);
  }
  X phix(double, const X& x) const { return X(s1 * x[0], s2 * x[1]); }
  // Stage cost and terminal cost (for the gradient check only).
  double stage(const X& x, const U& u) const {
    return 0.5 * (q1 * x[0] * x[0] + q2 * x[1] * x[1] + r * u[0] * u[0]) +
           quadratic_box_barrier(u[0], -u_max, u_max, rho).value;
  }
  double terminal(const X& x) const { return 0.5 * (s1 * x[0] * x[0] + s2 * x[1] * x[1]); }
};

constexpr int kVdpN = 10;
using VdpSolver = Cgmres<VanDerPolBarrier, kVdpN>;
using VdpStacked = VdpSolver::Stacked;

CgmresSettings vdp_settings() {
  CgmresSettings s;
  s.horizon_s = 1.0;
  s.zeta_1_s = 1.0 / kDt_s;
  s.sample_time_s = kDt_s;
  s.kmax = 4;
  return s;
}

double discretised_cost(const VanDerPolBarrier& p, const Eigen::Vector2d& x0, const VdpStacked& U, double T) {
  const double dtau = T / kVdpN;
  Eigen::Vector2d x = x0;
  double j = 0.0;
  for (int i = 0; i < kVdpN; ++i) {
    const VanDerPolBarrier::U u(U[i]);
    j += p.stage(x, u) * dtau;
    x += p.f(0.0, x, u) * dtau;
  }
  return j + p.terminal(x);
}

TEST(CgmresResidual, IsTheScaledGradientOfTheDiscretisedCost) {
  const VanDerPolBarrier p;
  const VdpSolver solver(p, vdp_settings());
  const Eigen::Vector2d x0(0.7, -0.3);
  VdpStacked U;
  for (int i = 0; i < kVdpN; ++i) U[i] = 0.3 * std::sin(0.7 * i);
  VdpStacked F;
  solver.optimality_residual(0.0, x0, U, F);
  const double dtau = 1.0 / kVdpN;
  for (int i = 0; i < kVdpN; ++i) {
    VdpStacked up = U, um = U;
    constexpr double kH = 1e-6;
    up[i] += kH;
    um[i] -= kH;
    const double grad = (discretised_cost(p, x0, up, 1.0) - discretised_cost(p, x0, um, 1.0)) / (2 * kH);
    EXPECT_NEAR(F[i] * dtau, grad, 1e-7) << "stage " << i;
  }
}

// The same problem with a per-state step gain D: the recursion is x + D f dtau and F must stay the exact (scaled)
// gradient of the cost under that recursion (the adjoint uses D lambda inside H_x and H_u).
struct VanDerPolWithGain : VanDerPolBarrier {
  X prediction_gain(double dtau) const { return X(1.0 / (1.0 + 3.0 * dtau), 0.5 + 0.4 * std::exp(-dtau)); }
};

TEST(CgmresResidual, WithAPredictionGainIsTheScaledGradientOfThatDiscretisedCost) {
  const VanDerPolWithGain p;
  const Cgmres<VanDerPolWithGain, kVdpN> solver(p, vdp_settings());
  const Eigen::Vector2d x0(0.7, -0.3);
  const double dtau = 1.0 / kVdpN;
  const Eigen::Vector2d d = p.prediction_gain(dtau);
  auto cost = [&](const VdpStacked& u) {
    Eigen::Vector2d x = x0;
    double j = 0.0;
    for (int i = 0; i < kVdpN; ++i) {
      const VanDerPolBarrier::U ui(u[i]);
      j += p.stage(x, ui) * dtau;
      const Eigen::Vector2d next = solver.prediction_step(0.0, x, ui, dtau);
      EXPECT_NEAR((next - x - d.cwiseProduct(p.f(0.0, x, ui)) * dtau).norm(), 0.0, 1e-15);
      x = next;
    }
    return j + p.terminal(x);
  };
  VdpStacked U;
  for (int i = 0; i < kVdpN; ++i) U[i] = 0.3 * std::sin(0.7 * i);
  VdpStacked F;
  solver.optimality_residual(0.0, x0, U, F);
  for (int i = 0; i < kVdpN; ++i) {
    VdpStacked up = U, um = U;
    constexpr double kH = 1e-6;
    up[i] += kH;
    um[i] -= kH;
    EXPECT_NEAR(F[i] * dtau, (cost(up) - cost(um)) / (2 * kH), 1e-7) << "stage " << i;
  }
  // Without a gain the step is forward Euler (eq. 32).
  const VdpSolver euler(VanDerPolBarrier{}, vdp_settings());
  EXPECT_EQ(euler.prediction_gain(dtau), Eigen::Vector2d::Ones());
}

TEST(CgmresNonlinear, VanDerPolTracksNewtonOptimumAndStaysStrictlyFeasible) {
  const VanDerPolBarrier p;
  VdpSolver solver(p, vdp_settings());
  Eigen::Vector2d x(2.0, 0.0);
  ASSERT_EQ(solver.initialize_full_horizon(0.0, x, VdpStacked::Zero()).status, CgmresStatus::kOk);
  double worst_du = 0.0;
  double worst_residual = 0.0;
  for (int step = 1; step <= 1000; ++step) {
    const double u = solver.input()[0];
    ASSERT_TRUE(strictly_inside_box(u, -p.u_max, p.u_max)) << "step " << step;
    for (int sub = 0; sub < 10; ++sub) x += p.f(0.0, x, VanDerPolBarrier::U(u)) * (kDt_s / 10);
    const double t = step * kDt_s;
    const CgmresInfo info = solver.update(t, x);
    ASSERT_EQ(info.status, CgmresStatus::kOk) << "step " << step;
    for (int i = 0; i < kVdpN; ++i) {
      ASSERT_TRUE(strictly_inside_box(solver.stacked_input()[i], -p.u_max, p.u_max));
    }
    if (step > 20 && step % 50 == 0) {
      VdpSolver reference(p, vdp_settings());
      ASSERT_EQ(reference.initialize_full_horizon(t, x, solver.stacked_input()).status, CgmresStatus::kOk);
      worst_du = std::max(worst_du, std::abs(reference.input()[0] - solver.input()[0]));
    }
    if (step > 20) worst_residual = std::max(worst_residual, info.residual_norm);
  }
  std::printf("van der Pol: worst |u - u_newton| = %.3g, worst ||F|| = %.3g, |x_end| = %.3g\n", worst_du,
              worst_residual, x.norm());
  EXPECT_LT(worst_du, 2e-2);  // first order in the 10 ms sample time, as in the LQ case (u ranges over +-1)
  EXPECT_LT(worst_residual, 5e-2);
  EXPECT_LT(x.norm(), 0.05);  // the oscillator is stabilised
}

TEST(CgmresNonlinear, SingleStageStartSolvesTheZeroHorizonCondition) {
  const VanDerPolBarrier p;
  VdpSolver solver(p, vdp_settings());
  const Eigen::Vector2d x(1.0, 2.0);
  const CgmresInfo info = solver.initialize_single_stage(0.0, x, VanDerPolBarrier::U::Zero());
  EXPECT_EQ(info.status, CgmresStatus::kOk);
  const VanDerPolBarrier::U u = solver.input();
  EXPECT_NEAR(p.hu(0.0, x, u, p.phix(0.0, x))[0], 0.0, 1e-9);
  EXPECT_TRUE(
      strictly_inside_box(u[0], -p.u_max, p.u_max));  // r u + lambda_2 = 0 would give u = -2 (x2 = 2): barrier holds
}

TEST(CgmresAllocation, UpdateDoesNotAllocate) {
  const VanDerPolBarrier p;
  VdpSolver solver(p, vdp_settings());
  Eigen::Vector2d x(2.0, 0.0);
  solver.initialize_full_horizon(0.0, x, VdpStacked::Zero());
  const std::size_t before = ::ev4wd::testing::allocation_count();
  for (int step = 1; step <= 100; ++step) {
    x += p.f(0.0, x, solver.input()) * kDt_s;
    solver.update(step * kDt_s, x);
  }
  EXPECT_EQ(::ev4wd::testing::allocation_count() - before, 0u);
  // The counter works: an allocation is seen.
  const std::size_t before2 = ::ev4wd::testing::allocation_count();
  {
    Eigen::VectorXd v(100);
    v.setZero();
    EXPECT_EQ(v.size(), 100);
  }
  EXPECT_GT(::ev4wd::testing::allocation_count(), before2);
}

}  // namespace
}  // namespace ev4wd

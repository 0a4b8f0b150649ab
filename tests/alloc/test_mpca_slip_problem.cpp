// Seed 001's MPCA problem (eqs. 19-29) and C/GMRES on it (Np = 6, dt = 10 ms, kmax = 4).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "alloc/mpca_slip_problem.hpp"
#include "alloc_counter.hpp"
#include "mpca_slip_sample.hpp"
#include "solver/cgmres.hpp"

namespace ev4wd {
namespace {

using test_inputs::kSpeed80kmh_m_s;
constexpr int kNp = 6;
using Solver = Cgmres<MpcaSlipProblem, kNp>;
using X = MpcaSlipProblem::X;
using U = MpcaSlipProblem::U;

MpcaSlipData cornering_data() {
  return test_inputs::mpca_cornering_data();
}

MpcaSlipProblem cornering_problem() {
  MpcaSlipProblem p;
  p.set_data(cornering_data());
  return p;
}

TEST(MpcaSlipProblem, EliminatedTorquesMeetTheVirtualControls) {
  const MpcaSlipProblem p = cornering_problem();
  const MpcaSlipProblem::Torques t = p.torques(U(120.0, 95.0));
  const double rw = p.params().wheel_radius_m, ds = p.params().track_m;
  EXPECT_NEAR(t.sum(), 450.0, 1e-9);                                       // eq. 22 row 1
  EXPECT_NEAR(ds / (2 * rw) * (-t[0] + t[1] - t[2] + t[3]), 600.0, 1e-9);  // eq. 22 row 2
}

TEST(MpcaSlipProblem, BoundsFollowFrictionCircleAndKeepRearTorquesInRange) {
  const MpcaSlipProblem p = cornering_problem();
  const MpcaSlipData d = cornering_data();
  const MpcaSlipBounds& b = p.bounds();
  for (std::size_t i = 0; i < kWheels; ++i) {
    const double adh = 0.308 * std::sqrt(0.85 * d.mu * d.mu * d.vertical_load_n[i] * d.vertical_load_n[i] -
                                         d.lateral_force_n[i] * d.lateral_force_n[i]);
    EXPECT_NEAR(b.u_max_nm[i], std::min(540.0, adh), 1e-9);
    EXPECT_NEAR(b.u_min_nm[i], std::max(-540.0, -adh), 1e-9);
  }
  EXPECT_FALSE(b.widened);
  for (int k = 0; k < 2; ++k) {
    for (const double ut : {b.ut_min_nm[k], b.ut_max_nm[k]}) {
      U u = U::Zero();
      u[k] = ut;
      const MpcaSlipProblem::Torques t = p.torques(u);
      const std::size_t rear = static_cast<std::size_t>(k) + 2;
      EXPECT_LE(t[k + 2], b.u_max_nm[rear] + 1e-9);
      EXPECT_GE(t[k + 2], b.u_min_nm[rear] - 1e-9);
    }
  }
}

TEST(MpcaSlipProblem, HamiltonianDerivativesMatchFiniteDifferences) {
  const MpcaSlipProblem p = cornering_problem();
  const X x(0.012, 0.009, 0.015, 0.011);
  const U u(130.0, 90.0);
  const X lambda(3.0e4, -2.0e4, 1.5e4, 4.0e4);
  auto hamiltonian = [&](const X& xx, const U& uu) { return p.stage_cost(xx, uu) + lambda.dot(p.f(0.0, xx, uu)); };
  const X hx = p.hx(0.0, x, u, lambda);
  for (int i = 0; i < 4; ++i) {
    const double h = 1e-7;
    X xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (hamiltonian(xp, u) - hamiltonian(xm, u)) / (2 * h);
    EXPECT_NEAR(hx[i], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "kappa " << i;
  }
  const U hu = p.hu(0.0, x, u, lambda);
  for (int k = 0; k < 2; ++k) {
    const double h = 1e-4;
    U up = u, um = u;
    up[k] += h;
    um[k] -= h;
    const double fd = (hamiltonian(x, up) - hamiltonian(x, um)) / (2 * h);
    EXPECT_NEAR(hu[k], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "u " << k;
  }
}

TEST(MpcaSlipProblem, KktStartMinimisesTheSingleStepCostInsideTheBox) {
  MpcaSlipParams params;
  params.rho = 0.0;  // compare with the barrier-free eq. 41 cost
  MpcaSlipProblem p(params);
  p.set_data(cornering_data());
  const X x0(0.01, 0.01, 0.012, 0.012);
  const U u = p.kkt_initial_input(x0);
  ASSERT_TRUE(p.strictly_feasible(u));
  for (int k = 0; k < 2; ++k) {  // interior optimum: stationary
    U up = u, um = u;
    up[k] += 1e-3;
    um[k] -= 1e-3;
    EXPECT_NEAR((p.stage_cost(x0, up) - p.stage_cost(x0, um)) / 2e-3, 0.0, 1e-3);
  }
  // A demand beyond the limits: the start sits xi inside the bound it hits.
  MpcaSlipData d = cornering_data();
  d.torque_prev_nm = {540.0, 540.0, -540.0, -540.0};  // front-right optimum 846 N m > 540
  d.total_torque_nm = 700.0;
  p.set_data(d);
  const U clamped = p.kkt_initial_input(x0);
  EXPECT_TRUE(p.strictly_feasible(clamped));
  EXPECT_NEAR(clamped[1], p.bounds().ut_max_nm[1], 1e-6);
}

// Plant for the closed loop: the slip model itself, integrated finely (data held).
X plant_step(const MpcaSlipProblem& p, const X& x, const U& u, double dt, int substeps = 20) {
  X y = x;
  for (int s = 0; s < substeps; ++s) y += p.f(0.0, y, u) * (dt / substeps);
  return y;
}

CgmresSettings mpca_settings() {
  CgmresSettings s;
  s.horizon_s = kNp * 0.01;  // Np divisions of dt = 10 ms (Table III)
  s.sample_time_s = 0.01;
  s.zeta_1_s = 100.0;
  s.kmax = 4;  // Table I
  return s;
}

// Low adhesion (mu = 0.45) and a demand near the adhesion limits: the u~ boxes of eq. 27 are narrow and the
// unconstrained optimum lies outside them.
MpcaSlipProblem low_mu_problem() {
  MpcaSlipData d = cornering_data();
  d.mu = 0.45;
  d.lateral_force_n = {1000.0, 1500.0, 500.0, 700.0};
  d.total_torque_nm = 1200.0;
  d.yaw_moment_nm = 800.0;
  d.torque_prev_nm = {600.0, 600.0, 0.0, 0.0};
  MpcaSlipProblem p;
  p.set_data(d);
  return p;
}

// feed_back_torques: T_prev of l_2 = the torques just applied (Section 3.4.1); otherwise T_prev stays as set, which
// keeps an active limit active for the whole run. max_residual < 0: not checked.
// vary(step, data): optional change of the demand before each update.
void run_closed_loop(const MpcaSlipProblem& problem, bool feed_back_torques, double max_du_nm, double max_residual,
                     int plant_substeps = 20, const std::function<void(int, MpcaSlipData&)>& vary = {}) {
  Solver solver(problem, mpca_settings());
  X x(0.008, 0.006, 0.010, 0.009);
  const U u0 = solver.problem().kkt_initial_input(x);
  Solver::Stacked U0;
  for (int i = 0; i < kNp; ++i) U0.segment<2>(2 * i) = u0;
  solver.set_stacked_input(0.0, U0);
  double worst_du = 0.0;
  double worst_residual_after = 0.0;
  for (int step = 1; step <= 200; ++step) {
    const U u = solver.input();
    ASSERT_TRUE(solver.problem().strictly_feasible(u)) << "step " << step;
    x = plant_step(solver.problem(), x, u, 0.01, plant_substeps);
    // l_2 penalises the change from the last applied torques: feed them back (Section 3.4.1).
    MpcaSlipData d = solver.problem().data();
    for (std::size_t i = 0; i < kWheels; ++i) d.slip_linearisation[i] = x[static_cast<int>(i)];  // as the strategy
    if (vary) vary(step, d);
    const MpcaSlipProblem::Torques t = solver.problem().torques(u);
    if (feed_back_torques) {
      for (std::size_t i = 0; i < kWheels; ++i) d.torque_prev_nm[i] = t[static_cast<int>(i)];
    }
    solver.problem().set_data(d);
    const CgmresInfo info = solver.update(step * 0.01, x);
    ASSERT_EQ(info.status, CgmresStatus::kOk) << "step " << step;
    // Optimality after the update, in units of dH/dT ~ 2 r dT: 2000 per N m of front torque change.
    Solver::Stacked f_after;
    solver.optimality_residual(step * 0.01, x, solver.stacked_input(), f_after);
    if (step > 5) worst_residual_after = std::max(worst_residual_after, f_after.norm());
    if (step % 40 == 0) {
      CgmresSettings tight = mpca_settings();
      tight.init_tolerance = 1e-6;
      Solver reference(solver.problem(), tight);
      const CgmresInfo ref = reference.initialize_full_horizon(step * 0.01, x, solver.stacked_input());
      // At an active limit the rho = 0.001 barrier optimum lies ~1e-8 N m inside the bound and ||F|| cannot be
      // driven below ~1e4 in double precision (dF/dU ~ rho / d^2): accept Newton's best point there.
      ASSERT_TRUE(ref.status == CgmresStatus::kOk || ref.status == CgmresStatus::kInitNotConverged);
      worst_du = std::max(worst_du, (reference.input() - solver.input()).cwiseAbs().maxCoeff());
    }
  }
  std::printf("MPCA C/GMRES: worst ||F|| after update %.3g, worst |u - u_newton| = %.3g N m\n", worst_residual_after,
              worst_du);
  EXPECT_LT(worst_du, max_du_nm);
  if (max_residual >= 0.0) {
    EXPECT_LT(worst_residual_after, max_residual);
  }
}

TEST(MpcaSlipCgmres, StaysStrictlyFeasibleAndTracksTheNewtonOptimum) {
  // N m, against torques of ~100-300 N m; ||F|| 10 ~ 0.005 N m of torque change (dH/dT ~ 2 r dT).
  run_closed_loop(cornering_problem(), true, 0.05, 10.0);
}

TEST(MpcaSlipCgmres, LowAdhesionWithActiveLimitsStaysStrictlyFeasible) {
  const MpcaSlipProblem p = low_mu_problem();
  ASSERT_FALSE(p.bounds().widened);
  // The unconstrained single-step optimum is outside the box: the start is clamped xi inside it.
  const U u0 = p.kkt_initial_input(X(0.008, 0.006, 0.010, 0.009));
  const bool at_a_bound =
      std::abs(u0[0] - p.bounds().ut_max_nm[0]) < 1e-6 || std::abs(u0[0] - p.bounds().ut_min_nm[0]) < 1e-6 ||
      std::abs(u0[1] - p.bounds().ut_max_nm[1]) < 1e-6 || std::abs(u0[1] - p.bounds().ut_min_nm[1]) < 1e-6;
  EXPECT_TRUE(at_a_bound);
  run_closed_loop(p, true, 0.05, -1.0);
  // With rho = 0.001 the barrier optimum sits nanometres (in N m) from the bound, where F is extremely stiff:
  // judge by the input against the Newton optimum, not by ||F||.
  run_closed_loop(p, false, 0.05, -1.0);
}

// ---- Low wheel speed: the horizon prediction of eq. 9 (eq. 32) --------------------------------------------------

// Vehicle A's wheel (J = 1 kg m^2, r_w = 0.298 m) at wheel speed w on a straight road, mu = 0.85, driving.
MpcaSlipParams vehicle_a_params() {
  MpcaSlipParams p;
  p.wheel_radius_m = 0.298;
  p.wheel_inertia_kg_m2 = 1.0;
  return p;
}

MpcaSlipData low_speed_data(double omega_rad_s, const X& slip) {
  MpcaSlipData d;
  d.slip_stiffness_n = {55e3, 55e3, 40e3, 40e3};
  d.vertical_load_n = {3300.0, 3300.0, 2200.0, 2200.0};
  d.mu = 0.85;
  for (std::size_t i = 0; i < kWheels; ++i) {
    d.omega_rad_s[i] = omega_rad_s;
    d.vx_centre_m_s[i] = omega_rad_s * 0.298 / (1.0 + slip[static_cast<int>(i)]);
    d.slip_linearisation[i] = slip[static_cast<int>(i)];
  }
  d.omega_dot_rad_s2 = {2.0, 2.0, 2.0, 2.0};
  d.ax_centre_m_s2 = {0.6, 0.6, 0.6, 0.6};
  d.torque_prev_nm = {70.0, 70.0, 45.0, 45.0};
  d.total_torque_nm = 240.0;
  d.yaw_moment_nm = 150.0;
  return d;
}

// The slips predicted over the horizon by the residual's recursion, for the KKT start repeated (what C/GMRES sees
// at a fresh start), against eq. 9 integrated finely with the same inputs.
struct PredictionCheck {
  double max_abs_slip = 0.0;
  double max_error = 0.0;  ///< against the fine integration of eq. 9, at the horizon's nodes
  double rate_dtau = 0.0;  ///< largest s_i dtau
};

PredictionCheck check_prediction(double omega_rad_s, bool exponential) {
  MpcaSlipParams params = vehicle_a_params();
  params.exponential_slip_step = exponential;
  MpcaSlipProblem p(params);
  const X x0(0.012, 0.0, 0.008, -0.002);  // off the quasi-static slip of the applied torques
  p.set_data(low_speed_data(omega_rad_s, x0));
  const Solver solver(p, mpca_settings());
  const U u0 = solver.problem().kkt_initial_input(x0);
  Solver::Stacked u;
  for (int i = 0; i < kNp; ++i) u.segment<2>(2 * i) = u0 + U(3.0 * i, -2.0 * i);
  Solver::Stacked f;
  solver.optimality_residual(0.0, x0, u, f);
  PredictionCheck c;
  for (const double s : solver.problem().relaxation_rate_1_s()) c.rate_dtau = std::max(c.rate_dtau, s * 0.01);
  X truth = x0;
  for (int i = 1; i <= kNp; ++i) {
    truth = plant_step(solver.problem(), truth, U(u.segment<2>(2 * (i - 1))), 0.01, 20000);
    const X& xi = solver.predicted_state(i);
    c.max_abs_slip = std::max(c.max_abs_slip, xi.allFinite() ? xi.cwiseAbs().maxCoeff() : HUGE_VAL);
    c.max_error = std::max(c.max_error, xi.allFinite() ? (xi - truth).cwiseAbs().maxCoeff() : HUGE_VAL);
  }
  return c;
}

TEST(MpcaSlipProblem, PredictionStaysBoundedForLargeRelaxationRateTimesStep) {
  // w = 30 .. 1 rad/s (the 1 / w floor): s dtau from ~4 to ~160. Forward Euler's factor |1 - s dtau| > 1 there.
  for (const double omega : {30.0, 14.0, 5.0, 1.0}) {
    const PredictionCheck exp_step = check_prediction(omega, true);
    const PredictionCheck euler = check_prediction(omega, false);
    std::printf("w %4.1f rad/s: s dtau %6.1f, exponential max |kappa| %.4f (error %.1e), Euler max |kappa| %.3g\n",
                omega, exp_step.rate_dtau, exp_step.max_abs_slip, exp_step.max_error, euler.max_abs_slip);
    EXPECT_GT(exp_step.rate_dtau, 2.0) << omega;
    // Bounded by the initial and the quasi-static slips (|kappa| <= 0.012 and ~0.004 here), and accurate: the
    // step is exact for the linearised relaxation.
    EXPECT_LT(exp_step.max_abs_slip, 0.013) << omega;
    EXPECT_LT(exp_step.max_error, 2e-4) << omega;
    EXPECT_GT(euler.max_abs_slip, 0.1) << omega;  // the paper's forward Euler step diverges
  }
}

TEST(MpcaSlipProblem, ExponentialStepGainIsForwardEulerInTheSmallStepLimit) {
  MpcaSlipData d = cornering_data();
  d.slip_linearisation = {0.01, 0.008, 0.012, 0.011};
  MpcaSlipProblem p;
  p.set_data(d);
  // T_i(t0 - dt) consistent with eq. 26 for u~ = (T_1, T_2), so that f(kappa, u~) carries exactly those torques.
  const U ut(d.torque_prev_nm[0], d.torque_prev_nm[1]);
  d.torque_prev_nm[2] = p.bounds().offset_nm[0] - ut[0];
  d.torque_prev_nm[3] = p.bounds().offset_nm[1] - ut[1];
  p.set_data(d);
  const X k(d.slip_linearisation[0], d.slip_linearisation[1], d.slip_linearisation[2], d.slip_linearisation[3]);
  for (int i = 0; i < 4; ++i) {
    // s_i = -df_i/dkappa_i of eq. 9 at the linearisation point.
    const double h = 1e-7;
    X kp = k, km = k;
    kp[i] += h;
    km[i] -= h;
    const double dfdk = (p.f(0.0, kp, ut)[i] - p.f(0.0, km, ut)[i]) / (2 * h);
    const double s = p.relaxation_rate_1_s()[static_cast<std::size_t>(i)];
    EXPECT_NEAR(s, -dfdk, 1e-6 * s) << i;
    EXPECT_GT(s, 50.0);  // ~85 1/s at 80 km/h (vehicle B)
    EXPECT_LT(s, 200.0);
  }
  const X g_small = p.prediction_gain(1e-6);
  const X g = p.prediction_gain(0.01);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(g_small[i], 1.0, 1e-3);
    const double z = p.relaxation_rate_1_s()[static_cast<std::size_t>(i)] * 0.01;
    EXPECT_NEAR(g[i], (1.0 - std::exp(-z)) / z, 1e-14);
    EXPECT_GT(g[i], 0.0);
    EXPECT_LT(g[i], 1.0);
  }
  MpcaSlipParams euler;
  euler.exponential_slip_step = false;
  MpcaSlipProblem pe(euler);
  pe.set_data(d);
  EXPECT_EQ(pe.prediction_gain(0.01), X::Ones());
}

TEST(MpcaSlipProblem, ResidualIsTheScaledGradientOfTheDiscretisedCostAtLowSpeed) {
  // The exact discrete adjoint of the exponential step (cgmres.hpp): F dtau = dJ/dU with
  // J = sum_i l(x_i, u~_i) dtau over x_{i+1} = x_i + d f dtau, at s dtau ~ 10.
  MpcaSlipProblem p(vehicle_a_params());
  const X x0(0.012, 0.0, 0.008, -0.002);
  p.set_data(low_speed_data(14.0, x0));
  const Solver solver(p, mpca_settings());
  const double dtau = 0.01;
  auto cost = [&](const Solver::Stacked& u) {
    X x = x0;
    double j = 0.0;
    for (int i = 0; i < kNp; ++i) {
      const U ui = u.segment<2>(2 * i);
      j += solver.problem().stage_cost(x, ui) * dtau;
      x = solver.prediction_step(0.0, x, ui, dtau);
    }
    return j;
  };
  const U u0 = solver.problem().kkt_initial_input(x0);
  Solver::Stacked u;
  for (int i = 0; i < kNp; ++i) u.segment<2>(2 * i) = u0 + U(4.0 * i - 5.0, 3.0 - 2.0 * i);
  ASSERT_TRUE(solver.problem().strictly_feasible(U(u.head<2>())));
  Solver::Stacked f;
  solver.optimality_residual(0.0, x0, u, f);
  for (int k = 0; k < Solver::kDim; ++k) {
    Solver::Stacked up = u, um = u;
    const double h = 1e-3;
    up[k] += h;
    um[k] -= h;
    const double fd = (cost(up) - cost(um)) / (2 * h);
    EXPECT_NEAR(f[k] * dtau, fd, 1e-6 * std::max(1.0, std::abs(fd))) << "component " << k;
  }
}

TEST(MpcaSlipCgmres, LowWheelSpeedStaysStrictlyFeasibleAndTracksTheNewtonOptimum) {
  // 15 km/h with vehicle A's wheels: s dtau ~ 10, where the paper's forward Euler prediction diverges.
  MpcaSlipProblem p(vehicle_a_params());
  p.set_data(low_speed_data(14.0, X(0.008, 0.006, 0.010, 0.009)));
  ASSERT_FALSE(p.bounds().widened);
  // A moving demand (+-150 N m total torque, +-300 N m yaw moment at 2 Hz), so that the optimum keeps moving.
  const auto vary = [](int step, MpcaSlipData& d) {
    const double phase = 2.0 * M_PI * 2.0 * 0.01 * step;
    d.total_torque_nm = 240.0 + 150.0 * std::sin(phase);
    d.yaw_moment_nm = 300.0 * std::cos(phase);
  };
  run_closed_loop(p, true, 0.05, -1.0, 400, vary);
  run_closed_loop(p, false, 0.05, -1.0, 400, vary);
}

TEST(MpcaSlipCgmres, UpdateAndSetDataDoNotAllocate) {
  Solver solver(cornering_problem(), mpca_settings());
  X x(0.008, 0.006, 0.010, 0.009);
  const U u0 = solver.problem().kkt_initial_input(x);
  Solver::Stacked U0;
  for (int i = 0; i < kNp; ++i) U0.segment<2>(2 * i) = u0;
  solver.set_stacked_input(0.0, U0);
  const MpcaSlipData d = cornering_data();
  const std::size_t before = ::ev4wd::testing::allocation_count();
  for (int step = 1; step <= 50; ++step) {
    solver.problem().set_data(d);
    x = plant_step(solver.problem(), x, solver.input(), 0.01);
    (void)solver.update(step * 0.01, x);
  }
  EXPECT_EQ(::ev4wd::testing::allocation_count() - before, 0u);
}

}  // namespace
}  // namespace ev4wd

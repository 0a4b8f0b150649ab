// LQR direct-yaw-moment control of seed 001 (eqs. 1-4, 11-14) and the 2x2 Riccati solver behind it.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "alloc_counter.hpp"
#include "control/lqr_dyc.hpp"
#include "control/riccati.hpp"

namespace ev4wd {
namespace {

constexpr double kSpeed80kmh_m_s = 80.0 / 3.6;

TEST(Riccati2x2, DecoupledSystemMatchesClosedForm) {
  // x1' = -x1 (uncontrolled, stable), x2' = 2 x2 + u. Q = diag(1, 3), R = 2.
  const Eigen::Matrix2d a = Eigen::Vector2d(-1.0, 2.0).asDiagonal();
  const Eigen::Vector2d b(0.0, 1.0);
  const Eigen::Matrix2d q = Eigen::Vector2d(1.0, 3.0).asDiagonal();
  const Care2Result res = solve_care_2x2(a, b, q, 2.0);
  ASSERT_TRUE(res.ok);
  const double p11_expected = 0.5;                                       // Lyapunov: -2 p11 + 1 = 0
  const double p22_expected = 2.0 * (2.0 + std::sqrt(4.0 + 3.0 / 2.0));  // r (a + sqrt(a^2 + q b^2 / r)) / b^2
  EXPECT_NEAR(res.p(0, 0), p11_expected, 1e-12);
  EXPECT_NEAR(res.p(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(res.p(1, 1), p22_expected, 1e-12);
}

TEST(Riccati2x2, LyapunovSolutionSatisfiesTheEquation) {
  Eigen::Matrix2d f;
  f << -1.0, 3.0, -2.0, -0.5;
  Eigen::Matrix2d w;
  w << 2.0, 0.3, 0.3, 1.0;
  const Eigen::Matrix2d p = solve_lyapunov_2x2(f, w);
  EXPECT_LT((f.transpose() * p + p * f + w).norm(), 1e-12);
}

TEST(LqrDyc, GainsSolveTheRiccatiEquationAcrossTheOperatingRange) {
  const LqrDyc ctl(LqrDycParams{});
  Eigen::Matrix2d q = Eigen::Matrix2d::Zero();
  q(0, 0) = 100.0;
  q(1, 1) = 1.0e7;
  for (const double mu : {0.3, 0.45, 0.85, 1.0}) {
    for (const double vx : {3.0, 10.0, kSpeed80kmh_m_s, 40.0}) {
      for (const double ax : {-4.0, 0.0, 3.0}) {
        const BicycleModel m = ctl.model(vx, mu, ax);
        const Care2Result care = solve_care_2x2(m.a, m.b, q, 1.0e-3);
        ASSERT_TRUE(care.ok) << "mu " << mu << " vx " << vx << " ax " << ax;
        const Eigen::Matrix2d resid = care_residual(m.a, m.b, q, 1.0e-3, care.p);
        EXPECT_LT(resid.norm(), 1e-8 * q.norm()) << "mu " << mu << " vx " << vx;
        const Eigen::Matrix2d closed = m.a - m.b * care.k;
        EXPECT_LT(closed.eigenvalues().real().maxCoeff(), 0.0);
        EXPECT_GT(care.p.eigenvalues().real().minCoeff(), 0.0);
      }
    }
  }
}

TEST(LqrDyc, LoadsAndStiffnessFollowEquationsThreeAndFour) {
  const LqrDycParams p;
  const LqrDyc ctl(p);
  const BicycleModel m0 = ctl.model(20.0, 1.0, 0.0);
  const double wheelbase = p.lf_m + p.lr_m;
  EXPECT_NEAR(2.0 * (m0.front_load_n + m0.rear_load_n), p.mass_kg * kGravity_m_s2, 1e-9);
  EXPECT_NEAR(m0.front_load_n, p.mass_kg * kGravity_m_s2 * p.lr_m / (2 * wheelbase), 1e-9);
  EXPECT_NEAR(m0.front_cornering_stiffness_n_rad, 59.7e3 * m0.front_load_n / 2722.0, 1e-6);
  const BicycleModel m_low_mu = ctl.model(20.0, 0.45, 0.0);
  EXPECT_NEAR(m_low_mu.rear_cornering_stiffness_n_rad, 0.45 * m0.rear_cornering_stiffness_n_rad, 1e-6);
  // Accelerating moves load to the rear, total unchanged.
  const BicycleModel m_acc = ctl.model(20.0, 1.0, 2.0);
  EXPECT_LT(m_acc.front_load_n, m0.front_load_n);
  EXPECT_NEAR(m_acc.front_load_n + m_acc.rear_load_n, m0.front_load_n + m0.rear_load_n, 1e-9);
}

TEST(LqrDyc, ReferenceYawRateIsTheModelSteadyStateBelowTheFrictionLimit) {
  LqrDycParams p;
  p.rear_cornering_stiffness0_n_rad = 75e3;  // make the model clearly understeering (K != 0)
  const LqrDyc ctl(p);
  const double vx = 15.0;
  const double steer = 0.01;
  const BicycleModel m = ctl.model(vx, 0.85, 0.0);
  ASSERT_GT(m.understeer_gradient_s2_m2, 0.0);
  const Eigen::Vector2d x_ss = -m.a.inverse() * m.d * steer;  // A x + D delta = 0
  EXPECT_NEAR(ctl.reference_yaw_rate_rad_s(m, vx, 0.85, steer), x_ss[1], 1e-12);
}

TEST(LqrDyc, ReferenceYawRateSaturatesAtZeroPointEightFiveMuGOverVx) {
  const LqrDyc ctl(LqrDycParams{});
  const BicycleModel m = ctl.model(kSpeed80kmh_m_s, 0.45, 0.0);
  const double limit = 0.85 * 0.45 * kGravity_m_s2 / kSpeed80kmh_m_s;
  EXPECT_NEAR(ctl.reference_yaw_rate_rad_s(m, kSpeed80kmh_m_s, 0.45, 0.2), limit, 1e-12);
  EXPECT_NEAR(ctl.reference_yaw_rate_rad_s(m, kSpeed80kmh_m_s, 0.45, -0.2), -limit, 1e-12);
}

TEST(LqrDyc, YawMomentOpposesTheErrorAndSaturatesAtFourKiloNewtonMetre) {
  const LqrDyc ctl(LqrDycParams{});
  LqrGainSchedule sched;
  LqrDycInput in;
  in.vx_m_s = kSpeed80kmh_m_s;
  in.mu = 0.85;
  in.yaw_rate_rad_s = 0.001;  // small excess yaw rate, straight steering
  const LqrDycOutput small = ctl.step(in, sched);
  ASSERT_TRUE(small.active);
  EXPECT_LT(small.yaw_moment_nm, 0.0);
  EXPECT_FALSE(small.saturated);
  in.yaw_rate_rad_s = 0.3;
  const LqrDycOutput big = ctl.step(in, sched);
  EXPECT_DOUBLE_EQ(big.yaw_moment_nm, -4000.0);
  EXPECT_TRUE(big.saturated);
  EXPECT_NEAR(big.unallocated_yaw_moment_nm, big.yaw_moment_unsaturated_nm + 4000.0, 1e-9);
}

TEST(LqrDyc, OptionalFeedforwardHoldsTheReferenceYawRate) {
  LqrDycParams p;
  p.use_feedforward = true;
  const LqrDyc ctl(p);
  LqrGainSchedule sched;
  const double steer = 0.01;
  const BicycleModel m = ctl.model(kSpeed80kmh_m_s, 0.85, 0.0);
  const double r_ref = ctl.reference_yaw_rate_rad_s(m, kSpeed80kmh_m_s, 0.85, steer);
  const LqrDycOutput out = ctl.step(LqrDycInput{kSpeed80kmh_m_s, 0.0, r_ref, steer, 0.85, 0.0}, sched);
  ASSERT_TRUE(out.active);
  EXPECT_DOUBLE_EQ(out.yaw_moment_unsaturated_nm, out.feedforward_nm);  // zero error: feedforward only
  // At beta = 0 and r = r_ref the yaw equation is in equilibrium with this moment.
  const double r_dot = m.a(1, 1) * r_ref + m.b[1] * out.yaw_moment_nm + m.d[1] * steer;
  EXPECT_NEAR(r_dot, 0.0, 1e-12);
}

TEST(LqrDyc, InactiveAtStandstillAndOnBadInput) {
  const LqrDyc ctl(LqrDycParams{});
  LqrGainSchedule sched;
  LqrDycInput in;
  in.vx_m_s = 0.0;
  in.yaw_rate_rad_s = 0.1;
  EXPECT_FALSE(ctl.step(in, sched).active);
  in.vx_m_s = 20.0;
  in.steer_rad = std::nan("");
  const LqrDycOutput out = ctl.step(in, sched);
  EXPECT_FALSE(out.active);
  EXPECT_EQ(out.yaw_moment_nm, 0.0);
}

TEST(LqrDyc, ReschedulesOnlyBeyondThresholdsWithoutAllocating) {
  const LqrDyc ctl(LqrDycParams{});
  LqrGainSchedule sched;
  LqrDycInput in;
  in.vx_m_s = 20.0;
  in.mu = 0.85;
  (void)ctl.step(in, sched);
  EXPECT_EQ(sched.solves, 1);
  const std::size_t before = ::ev4wd::testing::allocation_count();
  in.vx_m_s = 20.1;  // below the 0.2 m/s threshold
  (void)ctl.step(in, sched);
  EXPECT_EQ(sched.solves, 1);
  in.vx_m_s = 21.0;
  (void)ctl.step(in, sched);
  EXPECT_EQ(sched.solves, 2);
  in.mu = 0.45;
  (void)ctl.step(in, sched);
  EXPECT_EQ(sched.solves, 3);
  EXPECT_EQ(::ev4wd::testing::allocation_count() - before, 0u);
  // The scheduled gain equals a fresh solve at the scheduled point.
  const LqrGainSchedule fresh = ctl.compute_gains(21.0, 0.45, 0.0);
  EXPECT_LT((fresh.k - sched.k).norm(), 1e-9 * fresh.k.norm());
}

TEST(LqrDyc, ClosedLoopOnTheBicycleModelTracksTheReferenceBetterThanOpenLoop) {
  // Plant: the linear 2-DOF model itself, but with 20 % less rear stiffness than the controller assumes
  // (oversteering plant). Step steer at 80 km/h on mu = 0.85.
  const LqrDycParams p;
  const LqrDyc ctl(p);
  LqrDycParams plant_params = p;
  plant_params.rear_cornering_stiffness0_n_rad *= 0.8;
  const BicycleModel plant = LqrDyc(plant_params).model(kSpeed80kmh_m_s, 0.85, 0.0);
  auto run = [&](bool controlled) {
    LqrGainSchedule sched;
    Eigen::Vector2d x = Eigen::Vector2d::Zero();
    double err2 = 0.0;
    const double steer = 0.02;
    for (int k = 0; k < 2000; ++k) {
      LqrDycInput in{kSpeed80kmh_m_s, x[0], x[1], steer, 0.85, 0.0};
      const LqrDycOutput out = ctl.step(in, sched);
      const double dm = controlled ? out.yaw_moment_nm : 0.0;
      x += (plant.a * x + plant.b * dm + plant.d * steer) * 1e-3;
      err2 += (x[1] - out.ref_yaw_rate_rad_s) * (x[1] - out.ref_yaw_rate_rad_s) * 1e-3;
    }
    return err2;
  };
  EXPECT_LT(run(true), 0.1 * run(false));
}

}  // namespace
}  // namespace ev4wd

// Tire slip / slip-stiffness estimator of seed 001 (eqs. 6, 15-18) on synthetic wheels with known tires.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "estimation/slip_estimator.hpp"

namespace ev4wd {
namespace {

constexpr double kTrueStiffness_n = 60.0e3;  // linear tire, per unit slip
constexpr double kSample_s = 1.0e-3;
constexpr int kSubsteps = 20;  // plant integrates at 50 us (wheel-slip time constant ~10 ms)

using TireCurve = std::function<double(double)>;  // Fx(kappa)

// Magic-Formula-like tire of parameters.md: B 10, C 1.9, D = mu Fz, E 0.97.
double magic_formula_n(double kappa, double mu, double fz_n) {
  const double b = 10.0, c = 1.9, e = 0.97;
  const double bk = b * kappa;
  return mu * fz_n * std::sin(c * std::atan(bk - e * (bk - std::atan(bk))));
}

struct SyntheticRun {
  SlipEstimatorOutput last;
  SlipEstimatorState state;
  PerWheel<double> omega{};
  int samples = 0;
  double max_abs_slip = 0.0;
};

constexpr double kV0_m_s = 20.0;

SyntheticRun start(const SlipEstimator& est) {
  SyntheticRun run;
  run.state = est.initial_state();
  run.omega.fill(kV0_m_s / est.params().wheel_radius_m);
  return run;
}

// Straight driving at a slowly varying speed; all four wheels get torque(t) and the same tire. Continues `run`.
SyntheticRun run_wheels(const SlipEstimator& est, const TireCurve& tire, const std::function<double(double)>& torque,
                        double duration_s, SyntheticRun run) {
  const SlipEstimatorParams& p = est.params();
  PerWheel<double>& omega = run.omega;
  SlipEstimatorState& state = run.state;
  const double v0 = kV0_m_s;
  run.max_abs_slip = 0.0;
  const int steps = static_cast<int>(duration_s / kSample_s);
  for (int n = 0; n < steps; ++n) {
    const int k = run.samples++;
    const double t = k * kSample_s;
    const double vx = v0 + 2.0 * std::sin(0.3 * t);
    const double tq = torque(t);
    for (int s = 0; s < kSubsteps; ++s) {
      for (double& w : omega) {
        const double kappa = (w * p.wheel_radius_m - vx) / vx;
        w += (tq - p.wheel_radius_m * tire(kappa)) / p.wheel_inertia_kg_m2 * (kSample_s / kSubsteps);
      }
    }
    SlipEstimatorInput in;
    in.vx_m_s = vx + 2.0 * 0.3 * std::cos(0.3 * t) * kSample_s;  // speed at the end of the sample
    in.omega_rad_s = omega;
    in.torque_nm.fill(tq);
    run.last = est.step(in, kSample_s, state);
    run.max_abs_slip = std::max(run.max_abs_slip, std::abs(run.last.wheel[0].slip));
  }
  return run;
}

double excitation_nm(double t) {
  return 300.0 + 200.0 * std::sin(2.0 * kPi * 1.5 * t);
}

TEST(SlipKinematics, WheelCentreSpeedsFollowEquationFifteen) {
  const SlipEstimatorParams p;
  const double vx = 20.0, vy = 0.5, r = 0.3, delta = 0.05;
  const PerWheel<double> v = wheel_centre_vx(p, vx, vy, r, delta);
  const double half = 0.5 * p.track_m * r;
  EXPECT_NEAR(v[0], (vx - half) * std::cos(delta) + (vy + p.lf_m * r) * std::sin(delta), 1e-12);
  EXPECT_NEAR(v[1], (vx + half) * std::cos(delta) + (vy + p.lf_m * r) * std::sin(delta), 1e-12);
  EXPECT_NEAR(v[2], vx - half, 1e-12);
  EXPECT_NEAR(v[3], vx + half, 1e-12);
}

TEST(SlipKinematics, SlipRatioIsFiniteAndFlaggedAtStandstill) {
  const SlipRatio driving = slip_ratio(66.0, 20.0, 0.308, 1.0);
  EXPECT_NEAR(driving.slip, (66.0 * 0.308 - 20.0) / 20.0, 1e-12);
  EXPECT_FALSE(driving.low_speed);
  const SlipRatio still = slip_ratio(0.0, 0.0, 0.308, 1.0);
  EXPECT_EQ(still.slip, 0.0);
  EXPECT_TRUE(still.low_speed);
  const SlipRatio spin = slip_ratio(3.0, 0.2, 0.308, 1.0);  // launch: denominator held at 1 m/s
  EXPECT_NEAR(spin.slip, 3.0 * 0.308 - 0.2, 1e-12);
  EXPECT_TRUE(spin.low_speed);
}

TEST(SlipEstimator, RlsConvergesToTheStiffnessOfALinearTire) {
  const SlipEstimator est(SlipEstimatorParams{});
  const SyntheticRun run = run_wheels(
      est, [](double kappa) { return kTrueStiffness_n * kappa; }, excitation_nm, 3.0, start(est));
  ASSERT_GT(run.max_abs_slip, 0.005);
  for (std::size_t i = 0; i < kWheels; ++i) {
    const SlipWheelEstimate& w = run.last.wheel[i];
    EXPECT_TRUE(w.updated);
    EXPECT_NEAR(w.stiffness_n, kTrueStiffness_n, 0.01 * kTrueStiffness_n);
    // The force estimate is the tire force through the eq. 16 lag, as is the (lagged) regressor.
    const double regressor = run.state.wheel[i].slip_lag;
    EXPECT_NEAR(w.force_n, kTrueStiffness_n * regressor, 0.02 * std::abs(kTrueStiffness_n * regressor) + 5.0);
  }
}

TEST(SlipEstimator, RlsTracksTheSecantStiffnessOfAMagicFormulaTire) {
  const SlipEstimator est(SlipEstimatorParams{});
  const double mu = 0.85, fz = 3500.0;
  const SyntheticRun run = run_wheels(
      est, [&](double kappa) { return magic_formula_n(kappa, mu, fz); }, excitation_nm, 3.0, start(est));
  const double initial_slope = 10.0 * 1.9 * mu * fz;  // B C D
  const double secant_at_max = magic_formula_n(run.max_abs_slip, mu, fz) / run.max_abs_slip;
  const double c_hat = run.last.wheel[0].stiffness_n;
  EXPECT_LE(c_hat, 1.01 * initial_slope);
  EXPECT_GE(c_hat, 0.99 * secant_at_max);
  // The fitted line reproduces the force at the current slip (seed 001 Fig. 5's check).
  const SlipWheelEstimate& w = run.last.wheel[0];
  EXPECT_NEAR(c_hat * run.state.wheel[0].slip_lag, w.force_n, 0.05 * std::abs(w.force_n) + 5.0);
}

TEST(SlipEstimator, HoldsItsEstimateInTheDeadZone) {
  const SlipEstimator est(SlipEstimatorParams{});
  const TireCurve linear = [](double kappa) { return kTrueStiffness_n * kappa; };
  const SyntheticRun excited = run_wheels(est, linear, excitation_nm, 2.0, start(est));
  // Torque nearly off: the slip decays into the dead zone.
  const SyntheticRun learnt = run_wheels(
      est, linear, [](double) { return 5.0; }, 0.5, excited);
  ASSERT_TRUE(learnt.last.wheel[0].in_dead_zone);
  // Still coasting, now on a tire that would imply a very different stiffness: |kappa| stays tiny, nothing moves.
  const SyntheticRun coast = run_wheels(
      est, [](double kappa) { return 4.0 * kTrueStiffness_n * kappa; }, [](double) { return 5.0; }, 1.0, learnt);
  for (std::size_t i = 0; i < kWheels; ++i) {
    EXPECT_TRUE(coast.last.wheel[i].in_dead_zone);
    EXPECT_FALSE(coast.last.wheel[i].updated);
    EXPECT_EQ(coast.state.wheel[i].stiffness_n, learnt.state.wheel[i].stiffness_n);
    EXPECT_EQ(coast.state.wheel[i].covariance, learnt.state.wheel[i].covariance);
  }
}

TEST(SlipEstimator, StandstillIsFiniteAndDoesNotUpdate) {
  const SlipEstimator est(SlipEstimatorParams{});
  SlipEstimatorState state = est.initial_state();
  SlipEstimatorInput in;
  in.torque_nm.fill(200.0);
  for (int k = 0; k < 10; ++k) {
    const SlipEstimatorOutput out = est.step(in, kSample_s, state);
    for (const SlipWheelEstimate& w : out.wheel) {
      EXPECT_TRUE(std::isfinite(w.slip) && std::isfinite(w.force_n));
      EXPECT_TRUE(w.low_speed);
      EXPECT_FALSE(w.updated);
      EXPECT_EQ(w.stiffness_n, est.params().initial_stiffness_n);
    }
  }
}

TEST(SlipEstimator, ForceEstimateRemovesTheWheelInertiaTerm) {
  // Wheel spinning up freely in the air (Fx = 0): the torque all goes into J dw/dt, so F_hat -> 0.
  const SlipEstimatorParams p;
  const SlipEstimator est(p);
  SlipEstimatorState state = est.initial_state();
  SlipEstimatorInput in;
  in.vx_m_s = 10.0;
  in.torque_nm.fill(100.0);
  PerWheel<double> omega{};
  omega.fill(10.0 / p.wheel_radius_m);
  in.omega_rad_s = omega;
  SlipEstimatorOutput out = est.step(in, kSample_s, state);  // first sample: filters start settled
  EXPECT_NEAR(out.wheel[0].force_n, 100.0 / p.wheel_radius_m, 1e-9);
  for (int k = 0; k < 200; ++k) {
    for (double& w : omega) w += 100.0 / p.wheel_inertia_kg_m2 * kSample_s;  // dw/dt = T / J
    in.omega_rad_s = omega;
    out = est.step(in, kSample_s, state);
  }
  EXPECT_NEAR(out.wheel[0].force_n, 0.0, 1.0);
}

}  // namespace
}  // namespace ev4wd

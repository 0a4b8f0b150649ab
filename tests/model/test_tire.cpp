// The Magic Formula tire: the curve's peak and initial slope (reference parameters.md), combined slip.
#include <gtest/gtest.h>

#include <cmath>

#include "model/tire.hpp"

namespace ev4wd {
namespace {

constexpr double kFz_n = 2722.0;  // the load parameters.md quotes its checks at

struct Peak {
  double at = 0.0;
  double value = 0.0;
};

template <typename F>
Peak find_peak(F f, double lo, double hi) {
  Peak p;
  for (int i = 0; i <= 20000; ++i) {
    const double x = lo + (hi - lo) * i / 20000.0;
    const double v = f(x);
    if (v > p.value) {
      p = Peak{x, v};
    }
  }
  return p;
}

TEST(MagicFormulaTire, LongitudinalPeakAndInitialSlopeMatchTheDataSet) {
  const MagicFormulaTire tire{TireParams{}};
  const Peak pk = find_peak([&](double k) { return tire.pure_longitudinal_n(k, kFz_n, 1.0); }, 0.0, 0.5);
  EXPECT_NEAR(pk.at, 0.15, 0.03);             // peak near kappa 0.15
  EXPECT_NEAR(pk.value / kFz_n, 1.17, 0.02);  // mu_x 1.17
  const double h = 1e-5;
  const double slope = (tire.pure_longitudinal_n(h, kFz_n, 1.0) - tire.pure_longitudinal_n(-h, kFz_n, 1.0)) / (2 * h);
  EXPECT_NEAR(slope, 60.7e3, 0.01 * 60.7e3);  // about 60.7 kN per unit slip
  EXPECT_NEAR(tire.pure_longitudinal_slope_n(0.0, kFz_n, 1.0), slope, 1e-3 * slope);
  EXPECT_NEAR(
      tire.pure_longitudinal_slope_n(0.08, kFz_n, 1.0),
      (tire.pure_longitudinal_n(0.08 + h, kFz_n, 1.0) - tire.pure_longitudinal_n(0.08 - h, kFz_n, 1.0)) / (2 * h), 1.0);
}

TEST(MagicFormulaTire, LateralPeakAndCorneringStiffnessMatchTheDataSet) {
  const MagicFormulaTire tire{TireParams{}};
  // Fy opposes the slip angle: look at -Fy.
  const Peak pk = find_peak([&](double a) { return -tire.pure_lateral_n(a, kFz_n, 1.0); }, 0.0, 0.4);
  EXPECT_NEAR(pk.at * 180.0 / 3.14159265358979, 8.5, 1.0);  // peak near 8.5 deg
  EXPECT_NEAR(pk.value / kFz_n, 1.05, 0.02);                // mu_y 1.05
  const double h = 1e-6;
  const double slope = -(tire.pure_lateral_n(h, kFz_n, 1.0) - tire.pure_lateral_n(-h, kFz_n, 1.0)) / (2 * h);
  EXPECT_NEAR(slope, 59.7e3, 0.01 * 59.7e3);  // about 59.7 kN/rad
  EXPECT_NEAR(tire.cornering_stiffness_n_rad(kFz_n), slope, 0.005 * slope);
}

TEST(MagicFormulaTire, RoadAdhesionScalesThePeakNotTheSlope) {
  const MagicFormulaTire tire{TireParams{}};
  const Peak dry = find_peak([&](double k) { return tire.pure_longitudinal_n(k, kFz_n, 1.0); }, 0.0, 0.5);
  const Peak wet = find_peak([&](double k) { return tire.pure_longitudinal_n(k, kFz_n, 0.45); }, 0.0, 0.5);
  EXPECT_NEAR(wet.value / dry.value, 0.45, 0.005);
  EXPECT_NEAR(tire.pure_longitudinal_slope_n(0.0, kFz_n, 0.45), tire.pure_longitudinal_slope_n(0.0, kFz_n, 1.0),
              0.005 * tire.pure_longitudinal_slope_n(0.0, kFz_n, 1.0));
}

TEST(MagicFormulaTire, ZeroSlipGivesZeroForceSoSlipPowerIsNeverNegative) {
  const MagicFormulaTire tire{TireParams{}};
  EXPECT_EQ(tire.pure_longitudinal_n(0.0, kFz_n, 1.0), 0.0);
  for (double k : {-0.2, -0.01, -1e-4, 1e-4, 0.01, 0.2}) {
    EXPECT_GT(tire.pure_longitudinal_n(k, kFz_n, 1.0) * k, 0.0) << k;
  }
}

TEST(MagicFormulaTire, CombinedSlipReducesBothForces) {
  const MagicFormulaTire tire{TireParams{}};
  for (double kappa : {0.02, 0.1, 0.3}) {
    for (double alpha : {0.02, 0.1, 0.2}) {
      const TireForces f = tire.forces(kappa, alpha, kFz_n, 1.0);
      EXPECT_LT(std::abs(f.fx_n), std::abs(tire.pure_longitudinal_n(kappa, kFz_n, 1.0)) + 1e-9);
      EXPECT_LT(std::abs(f.fy_n), std::abs(tire.pure_lateral_n(alpha, kFz_n, 1.0)) + 0.02 * kFz_n);
    }
  }
  const TireForces none = tire.forces(0.1, 0.1, 0.0, 1.0);
  EXPECT_EQ(none.fx_n, 0.0);
  EXPECT_EQ(none.fy_n, 0.0);
}

}  // namespace
}  // namespace ev4wd

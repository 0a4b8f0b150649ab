// Seed 000 eq. 7: the force and yaw moment of four wheel torques, the matrix and the per-wheel columns alike.
#include <gtest/gtest.h>

#include "effectiveness/eq7.hpp"

namespace ev4wd {
namespace {

constexpr double kRadiusM = 0.298;  // vehicle-a
constexpr double kTrackM = 1.48;
constexpr double kYawArm = kTrackM / (2.0 * kRadiusM);  // d / 2R: N m of Mz per N m of torque

TEST(Eq7, TheMatrixIsOneOverRForForceAndPlusMinusDOverTwoRForTheMomentLeftMinusRightPlus) {
  const WheelEffectiveness eff(kRadiusM, kTrackM);
  for (Eigen::Index w = 0; w < 4; ++w) {
    EXPECT_EQ(eff.matrix()(0, w), 1.0 / kRadiusM);
    EXPECT_EQ(eff.matrix()(1, w), (w % 2 == 0 ? -1.0 : 1.0) * kYawArm) << "FL, RL left (-); FR, RR right (+)";
  }
  EXPECT_EQ(eq7_yaw_arm(kRadiusM, kTrackM), kYawArm);
}

TEST(Eq7, TheColumnsSumToTheMatrixProduct) {
  const WheelEffectiveness eff(kRadiusM, kTrackM);
  const PerWheel<double> t{120.0, -35.5, 80.25, 10.0};
  double fx = 0.0;
  double mz = 0.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    fx += eq7_wheel_fx_n(t[w], kRadiusM);
    mz += eq7_wheel_mz_nm(w, t[w], kRadiusM, kTrackM);
  }
  const Eigen::Vector2d b = eff.apply(t);
  EXPECT_NEAR(b(0), fx, 1e-12);
  EXPECT_NEAR(b(1), mz, 1e-12);
  EXPECT_NEAR(fx, (120.0 - 35.5 + 80.25 + 10.0) / kRadiusM, 1e-12);
  EXPECT_NEAR(mz, kYawArm * ((-35.5 + 10.0) - (120.0 + 80.25)), 1e-12);
}

TEST(Eq7, EqualTorquesMakeNoYawMomentAndALeftRightDifferenceNoForce) {
  const WheelEffectiveness eff(kRadiusM, kTrackM);
  EXPECT_EQ(eff.apply({50.0, 50.0, 50.0, 50.0})(1), 0.0);
  const Eigen::Vector2d turn = eff.apply({-50.0, 50.0, -50.0, 50.0});
  EXPECT_EQ(turn(0), 0.0);
  EXPECT_NEAR(turn(1), 200.0 * kYawArm, 1e-12) << "more torque on the right turns left (positive Mz)";
  EXPECT_EQ(eq7_side_sign(0), -1.0);
  EXPECT_EQ(eq7_side_sign(1), 1.0);
}

}  // namespace
}  // namespace ev4wd

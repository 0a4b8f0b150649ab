// The attainable set of eq. 7: the parallelogram image of the side sums' rectangle; a lost wheel's box is {0}.
#include <gtest/gtest.h>

#include "effectiveness/attainable_set.hpp"

namespace ev4wd {
namespace {

constexpr double kLimitNm = 100.0;
constexpr double kRadiusM = 0.298;  // vehicle-a
constexpr double kTrackM = 1.48;
constexpr double kYawArm = kTrackM / (2.0 * kRadiusM);
// Four wheels at +-100 N m: side sums in +-200 N m, |Fx| <= 400 / R, |Mz| <= d / 2R 400.
constexpr double kFxMaxN = 4.0 * kLimitNm / kRadiusM;
constexpr double kMzMaxNm = kYawArm * 4.0 * kLimitNm;
constexpr PerWheel<bool> kAllAlive{true, true, true, true};

PerWheel<TorqueLimits> limits(double nm = kLimitNm) {
  PerWheel<TorqueLimits> l{};
  for (auto& x : l) {
    x = TorqueLimits{nm, -nm};
  }
  return l;
}

TEST(AttainableSet, CornersAreTheMostForceBrakingAndYawMomentEitherWay) {
  const AttainableSet set = AttainableSet::of_limits(kRadiusM, kTrackM, limits(), kAllAlive);
  EXPECT_EQ(set.sides.left_min_nm, -200.0);
  EXPECT_EQ(set.sides.right_max_nm, 200.0);
  const auto c = set.corners();
  EXPECT_NEAR(c[0].fx_n, -kFxMaxN, 1e-9);  // (a_L, a_R): both sides braking
  EXPECT_NEAR(c[0].mz_nm, 0.0, 1e-9);
  EXPECT_NEAR(c[1].fx_n, 0.0, 1e-9);  // (b_L, a_R): left driving, right braking
  EXPECT_NEAR(c[1].mz_nm, -kMzMaxNm, 1e-9);
  EXPECT_NEAR(c[2].fx_n, kFxMaxN, 1e-9);  // (b_L, b_R): both driving
  EXPECT_NEAR(c[2].mz_nm, 0.0, 1e-9);
  EXPECT_NEAR(c[3].fx_n, 0.0, 1e-9);  // (a_L, b_R)
  EXPECT_NEAR(c[3].mz_nm, kMzMaxNm, 1e-9);
  for (const ForceMoment& p : c) {
    EXPECT_TRUE(set.contains(p.fx_n, p.mz_nm, 1e-9));
  }
}

TEST(AttainableSet, ContainsTheInsideAndNotTheOutsideOfItsEdges) {
  const AttainableSet set = AttainableSet::of_limits(kRadiusM, kTrackM, limits(), kAllAlive);
  EXPECT_TRUE(set.contains(0.0, 0.0));
  EXPECT_TRUE(set.contains(0.5 * kFxMaxN, 0.5 * kMzMaxNm));  // on the edge S_R = b_R
  EXPECT_FALSE(set.contains(0.5 * kFxMaxN + 1.0, 0.5 * kMzMaxNm));
  EXPECT_FALSE(set.contains(1.01 * kFxMaxN, 0.0));
  EXPECT_FALSE(set.contains(0.0, -1.01 * kMzMaxNm));
}

TEST(AttainableSet, ALostWheelsBoxIsZeroAndAsymmetricLimitsAreOrdered) {
  PerWheel<bool> alive = kAllAlive;
  alive[2] = false;  // rl
  PerWheel<TorqueLimits> lim = limits();
  lim[1] = TorqueLimits{-30.0, 60.0};  // given the wrong way round: the box is [-30, 60] still
  const AttainableSet set = AttainableSet::of_limits(kRadiusM, kTrackM, lim, alive);
  EXPECT_EQ(set.sides.left_min_nm, -100.0);  // fl alone
  EXPECT_EQ(set.sides.left_max_nm, 100.0);
  EXPECT_EQ(set.sides.right_min_nm, -130.0);  // fr [-30, 60] + rr [-100, 100]
  EXPECT_EQ(set.sides.right_max_nm, 160.0);
  const AttainableSet none = AttainableSet::of_limits(kRadiusM, kTrackM, lim, PerWheel<bool>{});
  for (const ForceMoment& p : none.corners()) {
    EXPECT_EQ(p.fx_n, 0.0);
    EXPECT_EQ(p.mz_nm, 0.0);
  }
}

TEST(AttainableSet, SideSumsOfPerWheelBoxesPairFrontAndRearOfEachSide) {
  const SideSums s = side_sums({-1.0, -2.0, -4.0, -8.0}, {16.0, 32.0, 64.0, 128.0});
  EXPECT_EQ(s.left_min_nm, -5.0);  // FL + RL
  EXPECT_EQ(s.left_max_nm, 80.0);
  EXPECT_EQ(s.right_min_nm, -10.0);  // FR + RR
  EXPECT_EQ(s.right_max_nm, 160.0);
}

}  // namespace
}  // namespace ev4wd

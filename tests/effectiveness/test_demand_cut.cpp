// The cut of a demand to the attainable set (the shared guard's saturation rule and the degraded-mode policy,
// docs/faults.md): a demand inside is returned bit for bit by every policy; outside, mz-first keeps the yaw moment
// and gives up force, fx-first the other way round, proportional keeps the demand's direction; every result is in
// the set. Seed 001's form (T_tot, dM over per-wheel boxes) is the same rule.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "effectiveness/demand_cut.hpp"
#include "effectiveness/eq7.hpp"

namespace ev4wd {
namespace {

constexpr double kLimitNm = 100.0;
constexpr double kRadiusM = 0.298;  // vehicle-a
constexpr double kTrackM = 1.48;
// Four wheels at +-100 N m: |Fx| <= 400 / R = 1342 N; Mz = d / 2R (R - L) within +-2 x 200 x 1.48 / 0.596 N m.
constexpr double kFxMaxN = 4.0 * kLimitNm / kRadiusM;
constexpr double kMzMaxNm = (kTrackM / (2.0 * kRadiusM)) * 4.0 * kLimitNm;
constexpr PerWheel<bool> kAllAlive{true, true, true, true};
constexpr DegradedPolicy kPolicies[] = {DegradedPolicy::kMzFirst, DegradedPolicy::kFxFirst,
                                        DegradedPolicy::kProportional};

PerWheel<TorqueLimits> limits(double nm = kLimitNm) {
  PerWheel<TorqueLimits> l{};
  for (auto& x : l) {
    x = TorqueLimits{nm, -nm};
  }
  return l;
}

TEST(AttainableDemand, ADemandInsideTheLimitsIsReturnedBitForBit) {
  const AttainableDemand a = attainable_demand(kRadiusM, kTrackM, 812.345678, -123.456789, limits(), kAllAlive);
  EXPECT_FALSE(a.saturated);
  EXPECT_EQ(a.fx_n, 812.345678);
  EXPECT_EQ(a.mz_nm, -123.456789);
}

TEST(AttainableDemand, ForceBeyondTheLimitsIsCutToWhatTheWheelsGiveAtTheDemandedMoment) {
  const WheelEffectiveness eff(kRadiusM, kTrackM);
  const double k = kTrackM / (2.0 * kRadiusM);
  const double mz = 100.0;
  const AttainableDemand a = attainable_demand(kRadiusM, kTrackM, 5000.0, mz, limits(), kAllAlive);
  EXPECT_TRUE(a.saturated);
  EXPECT_DOUBLE_EQ(a.mz_nm, mz);
  // R - L = Mz / k with R, L <= 200 N m: the most force is with R = 200, L = 200 - Mz / k.
  EXPECT_NEAR(a.fx_n, (400.0 - mz / k) / kRadiusM, 1e-9);
  EXPECT_NEAR(eff.matrix()(0, 0) * (200.0 + 200.0 - mz / k), a.fx_n, 1e-9);
}

TEST(AttainableDemand, TheYawMomentIsKeptBeforeTheForce) {
  // Full force and a large moment cannot both be had: the moment is kept whole, the force gives way.
  const AttainableDemand a = attainable_demand(kRadiusM, kTrackM, kFxMaxN, 0.5 * kMzMaxNm, limits(), kAllAlive);
  EXPECT_TRUE(a.saturated);
  EXPECT_DOUBLE_EQ(a.mz_nm, 0.5 * kMzMaxNm);
  EXPECT_NEAR(a.fx_n, 0.5 * kFxMaxN, 1e-9);  // R - L = 200 N m with R <= 200 N m: R = 200, L = 0
  // A moment beyond every allocation is cut to the most there is, with the force that leaves (none).
  const AttainableDemand b = attainable_demand(kRadiusM, kTrackM, 300.0, 3.0 * kMzMaxNm, limits(), kAllAlive);
  EXPECT_TRUE(b.saturated);
  EXPECT_NEAR(b.mz_nm, kMzMaxNm, 1e-9);
  EXPECT_NEAR(b.fx_n, 0.0, 1e-9);
  const AttainableDemand c = attainable_demand(kRadiusM, kTrackM, 300.0, -3.0 * kMzMaxNm, limits(), kAllAlive);
  EXPECT_NEAR(c.mz_nm, -kMzMaxNm, 1e-9);
}

TEST(AttainableDemand, ALostWheelGivesNothing) {
  PerWheel<bool> alive = kAllAlive;
  alive[0] = false;  // fl
  const AttainableDemand a = attainable_demand(kRadiusM, kTrackM, 2000.0, 0.0, limits(), alive);
  EXPECT_TRUE(a.saturated);
  // Mz = 0 needs R = L, and the left side has one wheel left: L, R <= 100 N m.
  EXPECT_NEAR(a.fx_n, 200.0 / kRadiusM, 1e-9);
  const AttainableDemand none = attainable_demand(kRadiusM, kTrackM, 10.0, 1.0, limits(), PerWheel<bool>{});
  EXPECT_TRUE(none.saturated);
  EXPECT_EQ(none.fx_n, 0.0);
  EXPECT_EQ(none.mz_nm, 0.0);
}

TEST(AttainableDemand, EveryPolicyReturnsADemandInsideBitForBitAndACornerUnchanged) {
  const AttainableSet set = AttainableSet::of_limits(kRadiusM, kTrackM, limits(), kAllAlive);
  for (const DegradedPolicy p : kPolicies) {
    SCOPED_TRACE(degraded_policy_name(p));
    const AttainableDemand a = cut_to_attainable(set, 812.345678, -123.456789, p);
    EXPECT_FALSE(a.saturated);
    EXPECT_EQ(a.fx_n, 812.345678);
    EXPECT_EQ(a.mz_nm, -123.456789);
    for (const ForceMoment& c : set.corners()) {
      const AttainableDemand at = cut_to_attainable(set, c.fx_n, c.mz_nm, p);
      EXPECT_FALSE(at.saturated);
      EXPECT_EQ(at.fx_n, c.fx_n);
      EXPECT_EQ(at.mz_nm, c.mz_nm);
    }
  }
}

TEST(AttainableDemand, FxFirstKeepsTheForceAndGivesUpTheMoment) {
  const AttainableDemand a =
      attainable_demand(kRadiusM, kTrackM, kFxMaxN, 0.5 * kMzMaxNm, limits(), kAllAlive, DegradedPolicy::kFxFirst);
  EXPECT_TRUE(a.saturated);
  EXPECT_NEAR(a.fx_n, kFxMaxN, 1e-9);
  EXPECT_NEAR(a.mz_nm, 0.0, 1e-9) << "all the force there is leaves no side difference";
  // A moment beyond every allocation at zero force: fx-first and mz-first agree (the force is met).
  const AttainableDemand b =
      attainable_demand(kRadiusM, kTrackM, 0.0, 3.0 * kMzMaxNm, limits(), kAllAlive, DegradedPolicy::kFxFirst);
  EXPECT_NEAR(b.fx_n, 0.0, 1e-9);
  EXPECT_NEAR(b.mz_nm, kMzMaxNm, 1e-9);
}

TEST(AttainableDemand, ProportionalKeepsTheDemandsDirectionOnTheSetsEdge) {
  const AttainableSet set = AttainableSet::of_limits(kRadiusM, kTrackM, limits(), kAllAlive);
  const AttainableDemand a = cut_to_attainable(set, 2.0 * kFxMaxN, -0.5 * kMzMaxNm, DegradedPolicy::kProportional);
  EXPECT_TRUE(a.saturated);
  EXPECT_NEAR(a.mz_nm / a.fx_n, -0.5 * kMzMaxNm / (2.0 * kFxMaxN), 1e-12);
  EXPECT_TRUE(set.contains(a.fx_n, a.mz_nm, 1e-9));
  EXPECT_FALSE(set.contains(1.001 * a.fx_n, 1.001 * a.mz_nm, 1e-9)) << "the largest factor: on the edge";
}

TEST(AttainableDemand, EveryPolicysCutLiesInTheSetAndMzFirstKeepsEveryAttainableMoment) {
  PerWheel<TorqueLimits> lim = limits();
  lim[0] = TorqueLimits{40.0, -100.0};  // fl derated when driving
  PerWheel<bool> alive = kAllAlive;
  alive[3] = false;  // rr lost
  const AttainableSet set = AttainableSet::of_limits(kRadiusM, kTrackM, lim, alive);
  const double mz_lo = (set.sides.right_min_nm - set.sides.left_max_nm) * kTrackM / (2.0 * kRadiusM);
  const double mz_hi = (set.sides.right_max_nm - set.sides.left_min_nm) * kTrackM / (2.0 * kRadiusM);
  for (double fx = -3000.0; fx <= 3000.0; fx += 250.0) {
    for (double mz = -1500.0; mz <= 1500.0; mz += 125.0) {
      for (const DegradedPolicy p : kPolicies) {
        const AttainableDemand a = cut_to_attainable(set, fx, mz, p);
        ASSERT_TRUE(set.contains(a.fx_n, a.mz_nm, 1e-6)) << degraded_policy_name(p) << " " << fx << " " << mz;
        EXPECT_EQ(a.saturated, !set.contains(fx, mz, kAttainableToleranceNm)) << fx << " " << mz;
        if (p == DegradedPolicy::kMzFirst && mz >= mz_lo && mz <= mz_hi) {
          EXPECT_NEAR(a.mz_nm, mz, 1e-9) << "an attainable moment is kept whole: " << fx << " " << mz;
        }
      }
    }
  }
}

TEST(DegradedPolicy, NamesRoundTripAndAnUnknownNameIsRefused) {
  for (const DegradedPolicy p : kPolicies) {
    EXPECT_EQ(parse_degraded_policy(degraded_policy_name(p)), p);
  }
  EXPECT_STREQ(degraded_policy_name(DegradedPolicy::kMzFirst), "mz-first");
  EXPECT_THROW(static_cast<void>(parse_degraded_policy("yaw-first")), std::invalid_argument);
}

TEST(SideBox, IsTheFrontTorquesIntervalThatKeepsTheRearInItsBox) {
  const SideBox b = side_box(-100.0, 100.0, -50.0, 50.0, 120.0);  // T_r = 120 - T_f in [-50, 50]
  EXPECT_EQ(b.lo, 70.0);
  EXPECT_EQ(b.hi, 100.0);
}

TEST(DemandLimit, LeavesAReachableDemandAloneAndOtherwiseKeepsTheYawMomentFirst) {
  const double r = 0.308;
  const double d = 1.675;
  const PerWheel<double> hi{300.0, 300.0, 200.0, 200.0};
  const PerWheel<double> lo{-300.0, -300.0, -200.0, -200.0};
  // Reachable: unchanged, not limited.
  const LimitedDemand ok = limit_demand_yaw_first(400.0, 500.0, lo, hi, r, d);
  EXPECT_FALSE(ok.limited);
  EXPECT_DOUBLE_EQ(ok.total_torque_nm, 400.0);
  EXPECT_DOUBLE_EQ(ok.yaw_moment_nm, 500.0);
  // Brute force over a grid of demands: the result is reachable; no reachable point has a closer yaw moment;
  // among those with the result's yaw moment, none has a closer total.
  const double k = 2.0 * r / d;
  for (double tt = -2400.0; tt <= 2400.0; tt += 150.0) {
    for (double mz = -3000.0; mz <= 3000.0; mz += 250.0) {
      const LimitedDemand l = limit_demand_yaw_first(tt, mz, lo, hi, r, d);
      const double sl = 0.5 * l.total_torque_nm - r * l.yaw_moment_nm / d;
      const double sr = 0.5 * l.total_torque_nm + r * l.yaw_moment_nm / d;
      ASSERT_GE(sl, lo[0] + lo[2] - 1e-9) << tt << " " << mz;
      ASSERT_LE(sl, hi[0] + hi[2] + 1e-9) << tt << " " << mz;
      ASSERT_GE(sr, lo[1] + lo[3] - 1e-9) << tt << " " << mz;
      ASSERT_LE(sr, hi[1] + hi[3] + 1e-9) << tt << " " << mz;
      for (double a = -500.0; a <= 500.0; a += 10.0) {    // left side sum
        for (double b = -500.0; b <= 500.0; b += 10.0) {  // right side sum
          const double mz_ab = (b - a) / k;
          if (std::abs(mz_ab - mz) < std::abs(l.yaw_moment_nm - mz) - 1e-6) {
            FAIL() << "closer yaw moment reachable for demand " << tt << ", " << mz;
          }
          if (std::abs(mz_ab - l.yaw_moment_nm) < 1e-9 &&
              std::abs(a + b - tt) < std::abs(l.total_torque_nm - tt) - 1e-6) {
            FAIL() << "closer total reachable at the same yaw moment for demand " << tt << ", " << mz;
          }
        }
      }
      EXPECT_EQ(l.limited, std::abs(l.total_torque_nm - tt) > 1e-9 || std::abs(l.yaw_moment_nm - mz) > 1e-9);
    }
  }
}

}  // namespace
}  // namespace ev4wd

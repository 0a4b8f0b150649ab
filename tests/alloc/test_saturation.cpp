// The saturation rule every strategy shares (AllocationStrategy::allocate): a demand beyond what the alive wheels'
// drive torque limits can give (seed 000 eq. 7) is flagged kSaturated, the unallocated Fx / Mz are reported against
// the demand as it came, and the yaw moment is kept before the longitudinal force.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "alloc/strategy.hpp"
#include "allocation_input.hpp"
#include "effectiveness/demand_cut.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

constexpr PerWheel<bool> kAllAlive{true, true, true, true};

AllocationInput input(const VehicleParams& v, double fx_n, double mz_nm) {
  return testing::drive_limited_input(v, fx_n, mz_nm);
}

/// The drive-limited strategies: their only limits are the drives' (seed 001's also model tire adhesion).
const char* const kDriveLimited[] = {"even", "static-qp", "mpc-motor"};

TEST(Saturation, EveryStrategyFlagsADemandBeyondTheDrivesAndReportsWhatItCouldNotGive) {
  const VehicleParams v = vehicle_a();
  const AllocationInput probe = input(v, 0.0, 0.0);
  PerWheel<TorqueLimits> lim{};
  for (std::size_t j = 0; j < kWheels; ++j) {
    lim[j] = probe.wheels[j].limits;
  }
  const double mz = 150.0;
  const AttainableDemand best = attainable_demand(v.wheel_radius_m, v.track_m, 1e5, mz, lim, kAllAlive);
  for (const std::string& name : strategy_names()) {
    if (name == "map-opt") {
      continue;  // needs a map file (tests/alloc/test_map_opt.cpp)
    }
    SCOPED_TRACE(name);
    auto s = make_strategy(name, StrategyContext{v, 1e-3});
    AllocationOutput out;
    for (int k = 0; k < 40; ++k) {  // let the MPCs' rate terms settle
      out = s->allocate(input(v, 3.0 * best.fx_n, mz));
    }
    EXPECT_NE(out.status & alloc_status::kSaturated, 0U);
    // What is not given is reported: at least the part beyond the drives.
    EXPECT_GE(out.fx_unallocated_n, 2.0 * best.fx_n - 1.0);
  }
  for (const char* name : kDriveLimited) {
    SCOPED_TRACE(name);
    auto s = make_strategy(name, StrategyContext{v, 1e-3});
    const AllocationOutput inside = s->allocate(input(v, 0.2 * best.fx_n, mz));
    EXPECT_EQ(inside.status & alloc_status::kSaturated, 0U);
    AllocationOutput out;
    for (int k = 0; k < 40; ++k) {
      out = s->allocate(input(v, 3.0 * best.fx_n, mz));
    }
    // The moment first: it is given (within the MPC's power trade-off), the force takes the cut.
    EXPECT_NEAR(out.mz_unallocated_nm, 0.0, 0.02 * mz);
    EXPECT_NEAR(out.fx_unallocated_n, 2.0 * best.fx_n, 0.02 * best.fx_n);
  }
}

TEST(Saturation, AWheelLostLeavesTheOthersAtTheirLimitsWithTheMomentKept) {
  const VehicleParams v = vehicle_a();
  for (const char* name : kDriveLimited) {
    SCOPED_TRACE(name);
    auto s = make_strategy(name, StrategyContext{v, 1e-3});
    AllocationInput in = input(v, 5000.0, 0.0);
    in.wheels[1].alive = false;  // fr
    AllocationOutput out;
    for (int k = 0; k < 40; ++k) {
      out = s->allocate(in);
    }
    EXPECT_NE(out.status & alloc_status::kSaturated, 0U);
    EXPECT_NEAR(out.mz_unallocated_nm, 0.0, 5.0);
    EXPECT_EQ(out.torque_planned_nm[1], 0.0);
  }
}

}  // namespace
}  // namespace ev4wd

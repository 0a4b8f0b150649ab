// The redistributed pseudo-inverse of seed 000 eq. 7 (effectiveness/eq7.hpp): the torques of a (Fx, Mz) demand over
// the alive wheels within their limits, the split of even and the fallback of the QP strategies.
#pragma once

#include "alloc/strategy.hpp"
#include "effectiveness/eq7.hpp"

namespace ev4wd {

struct SplitResult {
  PerWheel<double> torque_nm{};
  PerWheel<bool> saturated{};
  double fx_unallocated_n = 0.0;
  double mz_unallocated_nm = 0.0;
};

/// Minimum-norm torques for (Fx, Mz) over the alive wheels, clipped to each wheel's limits, with the residual
/// redistributed over the wheels that are not yet saturated (up to three passes). With all four wheels alive and
/// no limit active this is the equal split plus the left-right difference for Mz.
SplitResult redistributed_pseudo_inverse(const WheelEffectiveness& eff, double fx_n, double mz_nm,
                                         const PerWheel<TorqueLimits>& limits, const PerWheel<bool>& alive);

}  // namespace ev4wd

// `map-opt`: the loss-minimising allocation read from an offline optimal map (optref, Ipopt; docs/optref.md).
// Each step interpolates the map (trilinear, no allocation) at the measured speed and the demanded Fx and Mz, and
// realises the four torques through the wheels' FOC (torque commands). A torque past its wheel's present limit
// (the optimum sits on the current limit) moves to the same-side partner, which keeps Fx and Mz. Outside the
// grid, in a cell whose unsolved (infeasible) corners carry more than kMaxUnsolvedWeight, if the partner cannot
// take the excess either, or with a wheel lost it falls back to `even`'s redistributed pseudo-inverse and sets
// alloc_status::kFallback.
//
// The map's d-axis currents are not passed: the wheels take torque commands, and for the motor sets here
// (Ld = Lq) the map's interior optimum i_dt equals the wheel FOC's DAxisPolicy::kLossMinimising closed form at
// the same i_qt (test MapOpt.MapDAxisCurrentIsTheFocLossMinimisingOne), so that policy, a wheel setting, realises
// it exactly; with the default kZero policy every strategy runs at i_dt = 0.
#pragma once

#include "alloc/strategy.hpp"
#include "effectiveness/eq7.hpp"
#include "optref/optimal_map.hpp"

namespace ev4wd {

class MapOptStrategy final : public AllocationStrategy {
 public:
  /// A cell with unsolved corners is still used if they carry at most this share of the trilinear weight (the
  /// query lies next to the solved face, e.g. Mz = -0.4 N m in a cell whose Mz = -75 N m corners are infeasible);
  /// the demand residual of the renormalised interpolation is then corrected by B^+.
  static constexpr double kMaxUnsolvedWeight = 0.05;

  /// Loads ctx.map_path. Throws (at setup): std::invalid_argument without a map path, optref::MapFormatError for
  /// an unreadable or malformed file, optref::MapFingerprintMismatch if the map was built for other vehicle
  /// parameters than ctx.vehicle (params_fingerprint).
  explicit MapOptStrategy(const StrategyContext& ctx);
  static constexpr std::string_view kName = "map-opt";
  [[nodiscard]] std::string_view name() const override { return kName; }
  void on_reset() override;
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;

  [[nodiscard]] const optref::OptimalMap& map() const { return map_; }

 private:
  WheelEffectiveness eff_;
  Eigen::Matrix<double, 4, 2> pinv_;  ///< B^+ = B^T (B B^T)^-1 of eq. 7, all wheels
  optref::OptimalMap map_;
};

}  // namespace ev4wd

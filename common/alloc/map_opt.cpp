#include "alloc/map_opt.hpp"

#include <cmath>
#include <stdexcept>

#include "alloc/even.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

optref::OptimalMap load_for(const StrategyContext& ctx) {
  if (ctx.map_path.empty()) {
    throw std::invalid_argument(
        "strategy map-opt needs an optref map file (ev4wd-sim --map FILE; build one with ev4wd-optref map "
        "--vehicle ...)");
  }
  return optref::load_map(ctx.map_path, params_fingerprint(ctx.vehicle));
}

}  // namespace

MapOptStrategy::MapOptStrategy(const StrategyContext& ctx)
    : eff_(ctx.vehicle.wheel_radius_m, ctx.vehicle.track_m), map_(load_for(ctx)) {
  reset();
}

void MapOptStrategy::reset() {
  last_safe_ = AllocationOutput{};
  for (auto& c : last_safe_.commands) {
    c = WheelCommandIn{WheelMode::kTorque, 0.0, 0.0, 0.0};
  }
}

AllocationOutput MapOptStrategy::allocate(const AllocationInput& in) noexcept {
  if (input_has_non_finite(in)) {
    AllocationOutput held = last_safe_;
    held.status = alloc_status::kInputRejected;
    return held;
  }
  bool all_alive = true;
  bool any_alive = false;
  for (const WheelFeedback& f : in.wheels) {
    all_alive = all_alive && f.alive;
    any_alive = any_alive || f.alive;
  }
  AllocationOutput out;
  bool use_map = all_alive;
  if (use_map) {
    const optref::MapQuery q =
        optref::interpolate(map_, optref::Demand{in.vx_m_s, in.fx_demand_n, in.mz_demand_nm});
    use_map = q.valid && !q.outside_grid && !q.near_infeasible;
    for (std::size_t w = 0; use_map && w < kWheels; ++w) {
      const TorqueLimits& lim = in.wheels[w].limits;
      use_map = q.torque_nm[w] <= lim.max_nm && q.torque_nm[w] >= lim.min_nm;
    }
    if (use_map) {
      PerWheel<double> t{};
      for (std::size_t w = 0; w < kWheels; ++w) {
        t[w] = q.torque_nm[w];
      }
      torque_commands(t, in.wheels, out);
      // The corners meet their own demands, and both demands are linear along the grid axes, so the interpolated
      // torques meet the query's demand up to the solver tolerance; report the residual all the same.
      const Eigen::Vector2d fm = eff_.apply(t);
      out.fx_unallocated_n = in.fx_demand_n - fm(0);
      out.mz_unallocated_nm = in.mz_demand_nm - fm(1);
    }
  }
  if (!use_map) {
    PerWheel<TorqueLimits> limits{};
    PerWheel<bool> alive{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      limits[w] = in.wheels[w].limits;
      alive[w] = in.wheels[w].alive;
    }
    const SplitResult split = redistributed_pseudo_inverse(eff_, in.fx_demand_n, in.mz_demand_nm, limits, alive);
    torque_commands(split.torque_nm, in.wheels, out);
    out.saturated = split.saturated;
    out.fx_unallocated_n = split.fx_unallocated_n;
    out.mz_unallocated_nm = split.mz_unallocated_nm;
    out.status |= alloc_status::kFallback;
  }
  if (!any_alive) {
    out.status |= alloc_status::kNoWheels;
  }
  // The map's demand residual is solver tolerance (1e-6 N m per row), far below this threshold.
  if (std::abs(out.fx_unallocated_n) > 1e-3 || std::abs(out.mz_unallocated_nm) > 1e-3) {
    out.status |= alloc_status::kSaturated;
  }
  last_safe_ = out;
  return out;
}

}  // namespace ev4wd

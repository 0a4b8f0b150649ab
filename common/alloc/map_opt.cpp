#include "alloc/map_opt.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Dense>
#include <stdexcept>

#include "alloc/even.hpp"
#include "alloc/pseudo_inverse.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

optref::OptimalMap load_for(const StrategyContext& ctx) {
  check_options(ctx, MapOptStrategy::kName, {});  // before the map: a bad option is named even without one
  if (ctx.map_path.empty()) {
    throw std::invalid_argument(
        "strategy map-opt needs an optref map file (ev4wd-sim --map FILE; build one with ev4wd-optref map "
        "--vehicle ...)");
  }
  return optref::load_map(ctx.map_path, params_fingerprint(ctx.vehicle));
}

}  // namespace

MapOptStrategy::MapOptStrategy(const StrategyContext& ctx)
    : AllocationStrategy(ctx.vehicle), eff_(ctx.vehicle.wheel_radius_m, ctx.vehicle.track_m), map_(load_for(ctx)) {
  const WheelEffectiveness::Matrix& b = eff_.matrix();
  pinv_ = b.transpose() * (b * b.transpose()).inverse();
  reset();
}

void MapOptStrategy::on_reset() {}

AllocationOutput MapOptStrategy::allocate_checked(const AllocationInput& in) noexcept {
  bool all_alive = true;
  bool any_alive = false;
  for (const WheelFeedback& f : in.wheels) {
    all_alive = all_alive && f.alive;
    any_alive = any_alive || f.alive;
  }
  AllocationOutput out;
  bool use_map = all_alive;
  if (use_map) {
    const optref::MapQuery q = optref::interpolate(map_, optref::Demand{in.vx_m_s, in.fx_demand_n, in.mz_demand_nm});
    use_map = q.valid && !q.outside_grid && q.unsolved_weight <= kMaxUnsolvedWeight;
    PerWheel<double> t{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      t[w] = q.torque_nm[w];
    }
    if (q.unsolved_weight > 0.0) {
      // Renormalised over the solved corners, the torques meet a slightly different demand: add the minimum-norm
      // correction B^+ (demand - B T) (small, since the unsolved corners carried little weight).
      const Eigen::Vector2d r = Eigen::Vector2d(in.fx_demand_n, in.mz_demand_nm) - eff_.apply(t);
      const Eigen::Vector4d dt = pinv_ * r;
      for (std::size_t w = 0; w < kWheels; ++w) {
        t[w] += dt(static_cast<Eigen::Index>(w));
      }
    }
    // The optimum often holds a wheel exactly at its current limit, and interpolation or the wheel's own limit
    // computation (i_dt = 0) can put the value a little past it. A wheel and its same-side partner (FL-RL,
    // FR-RR) enter Fx and Mz with the same coefficients (eq. 7), so moving the excess to the partner keeps both
    // demands exactly; if the partner cannot take it either, fall back.
    for (const auto& [a, b] : {std::pair<std::size_t, std::size_t>{0, 2}, {1, 3}}) {
      for (const auto& [from, to] : {std::pair<std::size_t, std::size_t>{a, b}, {b, a}}) {
        const TorqueLimits& lim = in.wheels[from].limits;
        const double clamped = std::clamp(t[from], lim.min_nm, lim.max_nm);
        t[to] += t[from] - clamped;
        t[from] = clamped;
      }
    }
    for (std::size_t w = 0; use_map && w < kWheels; ++w) {
      const TorqueLimits& lim = in.wheels[w].limits;
      use_map = t[w] <= lim.max_nm && t[w] >= lim.min_nm;
    }
    if (use_map) {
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
  return out;
}

}  // namespace ev4wd

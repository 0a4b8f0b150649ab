#include "alloc/even.hpp"

#include "alloc/pseudo_inverse.hpp"

namespace ev4wd {

void torque_commands(const PerWheel<double>& torque_nm, const PerWheel<WheelFeedback>& wheels, AllocationOutput& out) {
  for (std::size_t w = 0; w < kWheels; ++w) {
    out.torque_planned_nm[w] = wheels[w].alive ? torque_nm[w] : 0.0;
    out.commands[w] = wheels[w].alive ? WheelCommandIn{WheelMode::kTorque, torque_nm[w], 0.0, 0.0} : WheelCommandIn{};
  }
}

EvenStrategy::EvenStrategy(const StrategyContext& ctx)
    : AllocationStrategy(ctx.vehicle), eff_(ctx.vehicle.wheel_radius_m, ctx.vehicle.track_m) {
  check_options(ctx, kName, {});
  reset();
}

void EvenStrategy::on_reset() {}

AllocationOutput EvenStrategy::allocate_checked(const AllocationInput& in) noexcept {
  PerWheel<TorqueLimits> limits{};
  PerWheel<bool> alive{};
  bool any_alive = false;
  for (std::size_t w = 0; w < kWheels; ++w) {
    limits[w] = in.wheels[w].limits;
    alive[w] = in.wheels[w].alive;
    any_alive = any_alive || alive[w];
  }
  const SplitResult split = redistributed_pseudo_inverse(eff_, in.fx_demand_n, in.mz_demand_nm, limits, alive);
  AllocationOutput out;
  torque_commands(split.torque_nm, in.wheels, out);
  out.saturated = split.saturated;
  out.fx_unallocated_n = split.fx_unallocated_n;
  out.mz_unallocated_nm = split.mz_unallocated_nm;
  if (!any_alive) {
    out.status |= alloc_status::kNoWheels;
  }
  return out;
}

}  // namespace ev4wd

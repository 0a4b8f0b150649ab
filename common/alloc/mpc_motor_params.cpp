// mpc-motor's options (--option mpc.*): names, defaults and ranges, shared by mpc-total (mpc_total.cpp).
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc/mpc_motor.hpp"

namespace ev4wd {

MpcMotorParams MpcMotorParams::from_options(const StrategyContext& ctx) {
  return from_options(ctx, MpcMotorStrategy::kName, {}, MpcMotorParams{});
}

MpcMotorParams MpcMotorParams::from_options(const StrategyContext& ctx, std::string_view strategy,
                                            const std::vector<std::string>& extra_keys,
                                            const MpcMotorParams& defaults) {
  std::vector<std::string> keys{"mpc.horizon",
                                "mpc.a",
                                "mpc.fx_scale_n",
                                "mpc.mz_scale_nm",
                                "mpc.power_scale_w",
                                "mpc.saturated_mz_priority",
                                "mpc.input_rate_weight",
                                "mpc.voltage_box_fraction",
                                "mpc.voltage_polygon_sides",
                                "mpc.current_polygon_sides",
                                "mpc.drive_torque_limits",
                                "mpc.adhesion_limits",
                                "mpc.friction_circle",
                                "mpc.friction_margin",
                                "mpc.max_qp_iterations",
                                "mpc.qp_time_budget_us",
                                "mpc.warm_active_set",
                                "mpc.incremental"};
  keys.insert(keys.end(), extra_keys.begin(), extra_keys.end());
  check_options(ctx, strategy, keys);
  MpcMotorParams p = defaults;
  p.horizon = static_cast<int>(option_or(ctx, "mpc.horizon", p.horizon));
  p.a = option_or(ctx, "mpc.a", p.a);
  p.fx_scale_n = option_or(ctx, "mpc.fx_scale_n", p.fx_scale_n);
  p.mz_scale_nm = option_or(ctx, "mpc.mz_scale_nm", p.mz_scale_nm);
  p.power_scale_w = option_or(ctx, "mpc.power_scale_w", p.power_scale_w);
  p.saturated_mz_priority = option_or(ctx, "mpc.saturated_mz_priority", p.saturated_mz_priority);
  p.input_rate_weight = option_or(ctx, "mpc.input_rate_weight", p.input_rate_weight);
  p.voltage_box_fraction = option_or(ctx, "mpc.voltage_box_fraction", p.voltage_box_fraction);
  p.voltage_polygon_sides = static_cast<int>(option_or(ctx, "mpc.voltage_polygon_sides", p.voltage_polygon_sides));
  p.current_polygon_sides = static_cast<int>(option_or(ctx, "mpc.current_polygon_sides", p.current_polygon_sides));
  p.drive_torque_limits = option_or(ctx, "mpc.drive_torque_limits", p.drive_torque_limits ? 1.0 : 0.0) != 0.0;
  p.adhesion_limits = option_or(ctx, "mpc.adhesion_limits", p.adhesion_limits ? 1.0 : 0.0) != 0.0;
  p.friction_circle = option_or(ctx, "mpc.friction_circle", p.friction_circle ? 1.0 : 0.0) != 0.0;
  p.friction_margin = option_or(ctx, "mpc.friction_margin", p.friction_margin);
  p.max_qp_iterations = static_cast<int>(option_or(ctx, "mpc.max_qp_iterations", p.max_qp_iterations));
  p.qp_time_budget_us = option_or(ctx, "mpc.qp_time_budget_us", p.qp_time_budget_us);
  p.warm_active_set = static_cast<int>(option_or(ctx, "mpc.warm_active_set", p.warm_active_set));
  p.incremental = option_or(ctx, "mpc.incremental", p.incremental ? 1.0 : 0.0) != 0.0;
  if (p.horizon < 1 || p.horizon > 30) {
    throw std::invalid_argument("mpc.horizon must be in 1..30");
  }
  if (!(p.a > 0.0 && p.a <= 1.0)) {
    throw std::invalid_argument("mpc.a must be in (0, 1]");
  }
  if (!(p.fx_scale_n > 0.0 && p.mz_scale_nm > 0.0 && p.power_scale_w > 0.0 && p.input_rate_weight > 0.0 &&
        p.saturated_mz_priority >= 1.0)) {
    throw std::invalid_argument("mpc scales and weights must be > 0, mpc.saturated_mz_priority >= 1");
  }
  if (!(p.voltage_box_fraction > 0.0 && p.voltage_box_fraction <= 1.0)) {
    throw std::invalid_argument("mpc.voltage_box_fraction must be in (0, 1]");
  }
  if (p.voltage_polygon_sides != 0 && (p.voltage_polygon_sides < 4 || p.voltage_polygon_sides % 2 != 0)) {
    throw std::invalid_argument("mpc.voltage_polygon_sides must be 0 or an even number >= 4");
  }
  if (p.current_polygon_sides != 0 && (p.current_polygon_sides < 4 || p.current_polygon_sides % 2 != 0)) {
    throw std::invalid_argument("mpc.current_polygon_sides must be 0 or an even number >= 4");
  }
  if (!(p.friction_margin > 0.0 && p.friction_margin <= 1.0)) {
    throw std::invalid_argument("mpc.friction_margin must be in (0, 1]");
  }
  if (p.max_qp_iterations < 1) {
    throw std::invalid_argument("mpc.max_qp_iterations must be >= 1");
  }
  if (!(p.qp_time_budget_us >= 0.0 && std::isfinite(p.qp_time_budget_us))) {
    throw std::invalid_argument("mpc.qp_time_budget_us must be >= 0 (0: no budget)");
  }
  if (p.warm_active_set != 0 && p.warm_active_set != 1) {
    throw std::invalid_argument("mpc.warm_active_set must be 0 (shifted) or 1 (the previous QP's)");
  }
  return p;
}

}  // namespace ev4wd

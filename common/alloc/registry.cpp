// The one table of strategy names. A new strategy adds its line here.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "alloc/even.hpp"
#include "alloc/map_opt.hpp"
#include "alloc/mpc_motor.hpp"
#include "alloc/mpc_total.hpp"
#include "alloc/mpca_slip.hpp"
#include "alloc/static_qp.hpp"
#include "alloc/strategy.hpp"
#include "alloc/twuo.hpp"
#include "effectiveness/demand_cut.hpp"
#include "effectiveness/eq7.hpp"

namespace ev4wd {
namespace {

template <typename T>
std::unique_ptr<AllocationStrategy> make(const StrategyContext& ctx) {
  return std::make_unique<T>(ctx);
}

template <MpcaSlipStrategy::Mode M>
std::unique_ptr<AllocationStrategy> make_mpca(const StrategyContext& ctx) {
  return std::make_unique<MpcaSlipStrategy>(ctx, M);
}

struct Entry {
  std::string_view name;
  StrategyFactory factory;
};

const Entry kStrategies[] = {
    {"even", &make<EvenStrategy>},
    {"static-qp", &make<StaticQpStrategy>},
    {"mpc-motor", &make<MpcMotorStrategy>},
    {"mpca-slip", &make_mpca<MpcaSlipStrategy::Mode::kCgmres>},
    {"mpca-slip-ipopt", &make_mpca<MpcaSlipStrategy::Mode::kIpopt>},  // offline converged reference
    {"twuo", &make<TwuoStrategy>},
    {"mpca-slip-shadow", &make_mpca<MpcaSlipStrategy::Mode::kCgmresShadow>},  // C/GMRES + Ipopt alongside
    {"map-opt", &make<MapOptStrategy>},
    {"mpc-total", &make<MpcTotalStrategy>},  // motor + inverter + tire slip (battery power)
};

}  // namespace

std::vector<std::string> strategy_names() {
  std::vector<std::string> names;
  for (const Entry& e : kStrategies) {
    names.emplace_back(e.name);
  }
  return names;
}

std::unique_ptr<AllocationStrategy> make_strategy(std::string_view name, const StrategyContext& ctx) {
  for (const Entry& e : kStrategies) {
    if (e.name == name) {
      return e.factory(ctx);
    }
  }
  std::string known;
  for (const Entry& e : kStrategies) {
    known += (known.empty() ? "" : ", ") + std::string(e.name);
  }
  throw std::invalid_argument("unknown strategy '" + std::string(name) + "' (known: " + known + ")");
}

namespace {

bool output_has_non_finite(const AllocationOutput& out) {
  bool ok = all_finite(out.fx_unallocated_n, out.mz_unallocated_nm, out.solve_time_us);
  for (std::size_t w = 0; w < kWheels; ++w) {
    const WheelCommandIn& c = out.commands[w];
    ok = ok && all_finite(c.torque_nm, c.u_d_v, c.u_q_v, out.torque_planned_nm[w]);
  }
  return !ok;
}

AllocationOutput zero_torque() {
  AllocationOutput out;
  for (auto& c : out.commands) {
    c = WheelCommandIn{WheelMode::kTorque, 0.0, 0.0, 0.0};
  }
  return out;
}

}  // namespace

AllocationOutput AllocationStrategy::allocate(const AllocationInput& in) noexcept {
  std::uint32_t reject = 0;
  if (input_has_non_finite(in)) {
    reject = alloc_status::kInputRejected;
  } else {
    // A stuck drive is a known disturbance (eq. 7: Fx_w = T_w / R, Mz_w = -+ d / (2R) T_w, left -, right +):
    // subtracted from the demand, the others allocate the rest.
    bool any_fixed = false;
    for (std::size_t w = 0; w < kWheels; ++w) {
      any_fixed = any_fixed || (in.wheels[w].alive && in.wheels[w].torque_fixed);
    }
    AllocationInput shifted;
    if (any_fixed) {
      shifted = in;
      for (std::size_t w = 0; w < kWheels; ++w) {
        if (in.wheels[w].alive && in.wheels[w].torque_fixed) {
          const double t = in.wheels[w].torque_nm;
          shifted.fx_demand_n -= eq7_wheel_fx_n(t, eq7_wheel_radius_m_);
          shifted.mz_demand_nm -= eq7_wheel_mz_nm(w, t, eq7_wheel_radius_m_, eq7_track_m_);
          shifted.wheels[w].alive = false;
        }
      }
    }
    const AllocationInput& demand = any_fixed ? shifted : in;
    // The saturation rule shared by every strategy: the demand beyond the drive limits is cut, by the degraded-mode
    // policy (Mz first by default).
    PerWheel<TorqueLimits> limits{};
    PerWheel<bool> alive{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      limits[w] = demand.wheels[w].limits;
      alive[w] = demand.wheels[w].alive;
    }
    const AttainableDemand a = attainable_demand(eq7_wheel_radius_m_, eq7_track_m_, demand.fx_demand_n,
                                                 demand.mz_demand_nm, limits, alive, policy_);
    AllocationOutput out;
    if (a.saturated) {
      AllocationInput attainable = demand;
      attainable.fx_demand_n = a.fx_n;
      attainable.mz_demand_nm = a.mz_nm;
      attainable.demand_saturated = true;
      out = allocate_checked(attainable);
      out.fx_unallocated_n += demand.fx_demand_n - a.fx_n;
      out.mz_unallocated_nm += demand.mz_demand_nm - a.mz_nm;
      out.status |= alloc_status::kSaturated;
    } else {
      out = allocate_checked(demand);
    }
    if (any_fixed) {
      for (std::size_t w = 0; w < kWheels; ++w) {
        if (in.wheels[w].alive && in.wheels[w].torque_fixed) {
          out.commands[w] = WheelCommandIn{WheelMode::kTorque, in.wheels[w].torque_nm, 0.0, 0.0};
          out.torque_planned_nm[w] = in.wheels[w].torque_nm;
        }
      }
    }
    if (!output_has_non_finite(out)) {
      held_ = out;
      return out;
    }
    reject = alloc_status::kFallback;
  }
  AllocationOutput held = held_;
  held.status = reject;
  held.solved = false;
  held.solve_time_us = 0.0;
  held.iterations = 0;
  return held;
}

void AllocationStrategy::reset() {
  held_ = zero_torque();
  on_reset();
}

void AllocationStrategy::record_qps(const std::string& path) {
  (void)path;
  throw std::invalid_argument("strategy '" + std::string(name()) + "' solves no QPs to record");
}

double option_or(const StrategyContext& ctx, const std::string& key, double fallback) {
  const auto it = ctx.options.find(key);
  return it == ctx.options.end() ? fallback : it->second;
}

void check_options(const StrategyContext& ctx, std::string_view strategy, const std::vector<std::string>& known) {
  for (const auto& [key, value] : ctx.options) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) {
        list += (list.empty() ? "" : ", ") + k;
      }
      throw std::invalid_argument("strategy '" + std::string(strategy) + "' does not know option '" + key +
                                  "' (known: " + (list.empty() ? "none" : list) + ")");
    }
    if (!std::isfinite(value)) {
      throw std::invalid_argument("strategy '" + std::string(strategy) + "': option '" + key + "' is not finite");
    }
  }
}

bool input_has_non_finite(const AllocationInput& in) {
  bool ok =
      all_finite(in.t_s, in.fx_demand_n, in.mz_demand_nm, in.vx_m_s, in.vy_m_s, in.yaw_rate_rad_s, in.steer_rad, in.mu);
  for (std::size_t w = 0; w < kWheels; ++w) {
    const WheelFeedback& f = in.wheels[w];
    ok = ok && all_finite(in.fz_n[w], in.fy_n[w], f.i_d_a, f.i_q_a, f.omega_rad_s, f.torque_nm, f.limits.max_nm,
                          f.limits.min_nm);
  }
  return !ok;
}

}  // namespace ev4wd

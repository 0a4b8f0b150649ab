// The one table of strategy names. A new strategy adds its line here.
#include <stdexcept>

#include "alloc/even.hpp"
#include "alloc/map_opt.hpp"
#include "alloc/strategy.hpp"

namespace ev4wd {
namespace {

template <typename T>
std::unique_ptr<AllocationStrategy> make(const StrategyContext& ctx) {
  return std::make_unique<T>(ctx);
}

struct Entry {
  std::string_view name;
  StrategyFactory factory;
};

const Entry kStrategies[] = {
    {"even", &make<EvenStrategy>},
    {"map-opt", &make<MapOptStrategy>},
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

bool input_has_non_finite(const AllocationInput& in) {
  bool ok = all_finite(in.t_s, in.fx_demand_n, in.mz_demand_nm, in.vx_m_s, in.vy_m_s, in.yaw_rate_rad_s,
                       in.steer_rad, in.mu);
  for (std::size_t w = 0; w < kWheels; ++w) {
    const WheelFeedback& f = in.wheels[w];
    ok = ok && all_finite(in.fz_n[w], f.i_d_a, f.i_q_a, f.omega_rad_s, f.torque_nm, f.limits.max_nm, f.limits.min_nm);
  }
  return !ok;
}

}  // namespace ev4wd

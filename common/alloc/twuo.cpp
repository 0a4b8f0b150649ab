#include "alloc/twuo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "alloc/even.hpp"
#include "alloc/pseudo_inverse.hpp"
#include "effectiveness/demand_cut.hpp"
#include "effectiveness/eq7.hpp"

namespace ev4wd {

TwuoStrategy::TwuoStrategy(const StrategyContext& ctx, const TwuoParams& params)
    : AllocationStrategy(ctx.vehicle),
      params_(params),
      wheel_radius_m_(ctx.vehicle.wheel_radius_m),
      track_m_(ctx.vehicle.track_m),
      eff_(ctx.vehicle.wheel_radius_m, ctx.vehicle.track_m),
      qp_(qp::Problem::zeros(4, 0)),
      warm_x_(Eigen::VectorXd::Zero(4)) {
  check_options(ctx, kName, {});
  if (solver_.setup(4, 0) != qp::Error::kOk) {
    throw std::invalid_argument("twuo: QP setup failed");
  }
  const double k = eq7_yaw_arm(wheel_radius_m_, track_m_);
  chi_ << 1.0, 1.0, 1.0, 1.0, -k, k, -k, k;
  reset();
}

void TwuoStrategy::on_reset() {
  have_warm_ = false;
  warm_x_.setZero();
  qp_failures_ = 0;
  friction_violations_ = 0;
  limited_steps_ = 0;
}

AllocationOutput TwuoStrategy::allocate_checked(const AllocationInput& in) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  AllocationOutput out;
  PerWheel<double> lo{};
  PerWheel<double> hi{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    // Eq. 24 box within the motor limits; a lost wheel is pinned at 0.
    const double fz = std::max(in.fz_n[w], 0.0);
    const double arg = params_.friction_margin * in.mu * in.mu * fz * fz - in.fy_n[w] * in.fy_n[w];
    const double adhesion = wheel_radius_m_ * std::sqrt(std::max(arg, 0.0));
    hi[w] = std::max(0.0, std::min({params_.torque_max_nm, adhesion, in.wheels[w].limits.max_nm}));
    lo[w] = std::min(0.0, std::max({-params_.torque_max_nm, -adhesion, in.wheels[w].limits.min_nm}));
    if (!in.wheels[w].alive) {
      lo[w] = hi[w] = 0.0;
    }
  }
  // A demand beyond what the box can give is first limited to the nearest reachable one, the yaw moment first
  // (the allocator's degraded-mode priority, effectiveness/demand_cut.hpp); eq. 43's v is the limited demand, so
  // Psi's compromise between T_tot and dM never trades the yaw moment for force at the limit.
  const LimitedDemand demand =
      limit_demand_yaw_first(in.fx_demand_n * wheel_radius_m_, in.mz_demand_nm, lo, hi, wheel_radius_m_, track_m_);
  if (demand.limited) {
    ++limited_steps_;
  }
  // Eq. 43 as 0.5 u'Hu + f'u: H = 2 (Omega + chi' Psi chi), f = -2 chi' Psi v.
  const double psi_t = params_.psi_scale / std::pow(4.0 * params_.torque_max_nm, 2);
  const double psi_m = params_.psi_scale / std::pow(params_.yaw_moment_scale_nm, 2);
  const Eigen::Vector2d psi(psi_t, psi_m);
  const Eigen::Vector2d v(demand.total_torque_nm, demand.yaw_moment_nm);
  Eigen::Matrix4d h = 2.0 * chi_.transpose() * psi.asDiagonal() * chi_;
  for (int i = 0; i < 4; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const double cap = std::max(wheel_radius_m_ * in.mu * in.fz_n[w], 1.0);
    h(i, i) += 2.0 / (cap * cap);
    qp_.lb[i] = lo[w];
    qp_.ub[i] = hi[w];
  }
  qp_.h = h;
  qp_.f = -2.0 * chi_.transpose() * psi.asDiagonal() * v;
  qp::WarmStart warm;
  if (have_warm_) {
    warm.x = &warm_x_;
  }
  const qp::Error err = solver_.solve(qp_, warm);
  PerWheel<double> t{};
  const bool ok = err == qp::Error::kOk &&
                  (solver_.info().status == qp::Status::kSolved || solver_.info().status == qp::Status::kInaccurate) &&
                  solver_.solution().x.allFinite();
  if (ok) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      t[w] = std::clamp(solver_.solution().x[static_cast<Eigen::Index>(w)], lo[w], hi[w]);
    }
    warm_x_ = solver_.solution().x;
    have_warm_ = true;
    out.iterations = solver_.info().iterations;
    if (solver_.info().status == qp::Status::kInaccurate) {
      out.status |= alloc_status::kInaccurate;
    }
  } else {
    ++qp_failures_;
    PerWheel<TorqueLimits> limits{};
    PerWheel<bool> alive{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      limits[w] = TorqueLimits{hi[w], lo[w]};
      alive[w] = in.wheels[w].alive;
    }
    t = redistributed_pseudo_inverse(eff_, demand.total_torque_nm / wheel_radius_m_, demand.yaw_moment_nm, limits,
                                     alive)
            .torque_nm;
    out.status |= alloc_status::kFallback;
    have_warm_ = false;
  }
  out.solve_time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  out.solved = true;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (t[w] > hi[w] + 1e-9 || t[w] < lo[w] - 1e-9) {
      ++friction_violations_;
    }
    out.saturated[w] = t[w] >= hi[w] - 1e-9 || t[w] <= lo[w] + 1e-9;
  }
  torque_commands(t, in.wheels, out);
  const Eigen::Vector2d achieved = eff_.apply(t);
  out.fx_unallocated_n = in.fx_demand_n - achieved[0];
  out.mz_unallocated_nm = in.mz_demand_nm - achieved[1];
  // Saturated: the demand is beyond the box, or eq. 43's soft tracking left more than 1 N / 1 N m of it.
  if (demand.limited || std::abs(out.fx_unallocated_n) > 1.0 || std::abs(out.mz_unallocated_nm) > 1.0) {
    out.status |= alloc_status::kSaturated;
  }
  return out;
}

std::vector<std::pair<std::string, double>> TwuoStrategy::diagnostics() const {
  return {{"qp_failures", static_cast<double>(qp_failures_)},
          {"friction_circle_violations", static_cast<double>(friction_violations_)},
          {"demand_limited_steps", static_cast<double>(limited_steps_)}};
}

}  // namespace ev4wd

#include "alloc/static_qp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "alloc/even.hpp"
#include "alloc/pseudo_inverse.hpp"

namespace ev4wd {

StaticQpSplit::StaticQpSplit(const StrategyContext& ctx, const StaticQpParams& params)
    : eff_(ctx.vehicle.wheel_radius_m, ctx.vehicle.track_m),
      params_(params),
      problem_(qp::Problem::zeros(4, 0)),
      warm_x_(Eigen::VectorXd::Zero(4)) {
  const Eigen::Matrix2d w =
      Eigen::Vector2d(1.0 / (params.fx_scale_n * params.fx_scale_n), 1.0 / (params.mz_scale_nm * params.mz_scale_nm))
          .asDiagonal();
  const Eigen::Matrix<double, 2, 4>& b = eff_.matrix();
  problem_.h = 2.0 * (b.transpose() * w * b + params.torque_weight * Eigen::Matrix4d::Identity());
  if (solver_.setup(4, 0) != qp::Error::kOk) {
    throw std::logic_error("static-qp: QP setup failed");
  }
}

bool StaticQpSplit::split(const AllocationInput& in, AllocationOutput& out) {
  const Eigen::Matrix2d w = Eigen::Vector2d(1.0 / (params_.fx_scale_n * params_.fx_scale_n),
                                            1.0 / (params_.mz_scale_nm * params_.mz_scale_nm))
                                .asDiagonal();
  const Eigen::Vector2d v(in.fx_demand_n, in.mz_demand_nm);
  problem_.f = -2.0 * eff_.matrix().transpose() * w * v;
  for (std::size_t j = 0; j < kWheels; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const bool alive = in.wheels[j].alive;
    problem_.lb(i) = alive ? in.wheels[j].limits.min_nm : 0.0;
    problem_.ub(i) = alive ? in.wheels[j].limits.max_nm : 0.0;
    warm_x_(i) = std::clamp(warm_x_(i), problem_.lb(i), problem_.ub(i));
  }
  const qp::Error e = solver_.solve(problem_, qp::WarmStart{&warm_x_, {}, {}});
  const bool ok = e == qp::Error::kOk &&
                  (solver_.info().status == qp::Status::kSolved || solver_.info().status == qp::Status::kInaccurate);
  PerWheel<double> t{};
  if (ok) {
    for (std::size_t j = 0; j < kWheels; ++j) {
      t[j] = solver_.solution().x(static_cast<Eigen::Index>(j));
      out.saturated[j] = solver_.solution().bound_state[j] != qp::ActiveState::kInactive;
    }
    warm_x_ = solver_.solution().x;
    out.iterations = solver_.info().iterations;
  } else {
    PerWheel<TorqueLimits> lim{};
    PerWheel<bool> alive{};
    for (std::size_t j = 0; j < kWheels; ++j) {
      lim[j] = in.wheels[j].limits;
      alive[j] = in.wheels[j].alive;
    }
    const SplitResult s = redistributed_pseudo_inverse(eff_, in.fx_demand_n, in.mz_demand_nm, lim, alive);
    t = s.torque_nm;
    out.saturated = s.saturated;
  }
  torque_commands(t, in.wheels, out);
  const Eigen::Vector2d achieved = eff_.apply(out.torque_planned_nm);
  out.fx_unallocated_n = v(0) - achieved(0);
  out.mz_unallocated_nm = v(1) - achieved(1);
  return ok;
}

std::unique_ptr<qp::QpRecorder> open_qp_dump(const std::string& path) {
  auto recorder = std::make_unique<qp::QpRecorder>(path);
  if (!recorder->ok()) {
    throw std::runtime_error(path + ": cannot open QP dump file");
  }
  return recorder;
}

void StaticQpStrategy::record_qps(const std::string& path) {
  recorder_ = open_qp_dump(path);
  split_.set_recorder(recorder_.get());
}

StaticQpStrategy::StaticQpStrategy(const StrategyContext& ctx)
    : AllocationStrategy(ctx.vehicle), split_(ctx, StaticQpParams{}) {
  check_options(ctx, kName, {});
  reset();
}

void StaticQpStrategy::on_reset() {}

AllocationOutput StaticQpStrategy::allocate_checked(const AllocationInput& in) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  AllocationOutput out;
  if (!split_.split(in, out)) {
    out.status |= alloc_status::kFallback;
  }
  out.solve_time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace ev4wd

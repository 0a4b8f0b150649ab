// `static-qp`: seed 000's benchmark (Sec. IV-A): a static QP torque split every step,
//   min_T  (B T - v)' W (B T - v) + eps |T|^2   s.t.  T_min <= T <= T_max  (lost wheels fixed at 0),
// with B the effectiveness of eq. 7 and v = (sum Fx, Mz); each torque is realised by that wheel's closed-loop FOC.
// With equal weights it distributes evenly (the paper's benchmark torques are "always evenly distributed").
#pragma once

#include <chrono>

#include <memory>
#include "alloc/strategy.hpp"
#include "effectiveness/eq7.hpp"

#include "solver/qp.hpp"
#include "solver/qp_recorder.hpp"

namespace ev4wd {

/// Opens a QP dump file for a strategy's record_qps(); throws std::runtime_error naming the file if it cannot.
std::unique_ptr<qp::QpRecorder> open_qp_dump(const std::string& path);

struct StaticQpParams {
  double fx_scale_n = 5.0;  ///< tracking weights 1 / scale^2 (same scales as mpc-motor)
  double mz_scale_nm = 5.0;
  double torque_weight = 1e-6;  ///< eps, per (N m)^2: makes the split unique (minimum norm)
};

/// The QP split itself, reusable (mpc-motor falls back to it). allocate() never allocates after construction.
class StaticQpSplit {
 public:
  StaticQpSplit(const StrategyContext& ctx, const StaticQpParams& params);
  /// Returns false if the QP did not solve (then `out` holds the redistributed pseudo-inverse split).
  bool split(const AllocationInput& in, AllocationOutput& out);
  void set_recorder(qp::QpRecorder* recorder) { solver_.set_recorder(recorder); }

 private:
  WheelEffectiveness eff_;
  StaticQpParams params_;
  qp::Problem problem_;
  qp::Solver solver_;
  Eigen::VectorXd warm_x_;
};

class StaticQpStrategy final : public AllocationStrategy {
 public:
  explicit StaticQpStrategy(const StrategyContext& ctx);
  static constexpr std::string_view kName = "static-qp";
  [[nodiscard]] std::string_view name() const override { return kName; }
  void on_reset() override;
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;
  [[nodiscard]] bool solves() const override { return true; }
  void record_qps(const std::string& path) override;

 private:
  StaticQpSplit split_;
  std::unique_ptr<qp::QpRecorder> recorder_;
};

}  // namespace ev4wd

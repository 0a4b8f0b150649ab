// `twuo`: tire workload usage optimisation, seed 001's baseline (eq. 43, after Zhang and Goehlich 2017):
//   min_u  u' Omega u + (chi u - v)' Psi (chi u - v)   s.t.  u_min <= u <= u_max
//   Omega = diag(1 / (r_w mu Fz_i)^2), chi u = (T_tot, dM) (eq. 22: T_tot = sum T_i, dM = d_s / (2 r_w) (T_r - T_l)),
//   v = (r_w Fx_demand, Mz_demand), Psi a diagonal penalty that meets the virtual controls (not given in the paper:
//   psi_scale / (4 T_max)^2 and psi_scale / dM_max^2, see TwuoParams), u_min, u_max the friction-circle box of eq. 24
//   (same margin eta as mpca-slip) within the motor limits.
// Solved at every control step by our dense QP solver (common/solver/qp.hpp; the paper used fmincon SQP), warm
// started from the previous solution. A demand beyond the box is first limited to the nearest reachable one, the yaw
// moment first (effectiveness/demand_cut.hpp), and flagged kSaturated; what is left unallocated is reported.
#pragma once

#include "alloc/strategy.hpp"
#include "effectiveness/eq7.hpp"
#include "solver/qp.hpp"

namespace ev4wd {

struct TwuoParams {
  double friction_margin = 0.85;  ///< eta of eq. 24 (as mpca-slip)
  double torque_max_nm = 540.0;   ///< IWM limits (Table III)
  double psi_scale = 1.0e4;       ///< Psi = psi_scale diag(1 / (4 T_max)^2, 1 / yaw_moment_scale^2)
  double yaw_moment_scale_nm = 4000.0;
};

class TwuoStrategy final : public AllocationStrategy {
 public:
  explicit TwuoStrategy(const StrategyContext& ctx, const TwuoParams& params = TwuoParams{});
  static constexpr std::string_view kName = "twuo";
  [[nodiscard]] std::string_view name() const override { return kName; }
  void on_reset() override;
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;
  [[nodiscard]] bool solves() const override { return true; }
  [[nodiscard]] std::vector<std::pair<std::string, double>> diagnostics() const override;

 private:
  TwuoParams params_;
  double wheel_radius_m_;
  double track_m_;
  WheelEffectiveness eff_;
  qp::Solver solver_;
  qp::Problem qp_;
  Eigen::Matrix<double, 2, 4> chi_;
  Eigen::VectorXd warm_x_;
  bool have_warm_ = false;
  std::uint64_t qp_failures_ = 0;
  std::uint64_t friction_violations_ = 0;
  std::uint64_t limited_steps_ = 0;
};

}  // namespace ev4wd

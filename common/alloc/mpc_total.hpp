// `mpc-total`: one allocation objective over every loss between the battery and the road. mpc-motor's
// voltage-level MPC (mpc_motor.hpp: seed 000 eqs. 12-17, the same prediction, current polygon, voltage boxes,
// torque-limit rows, warm start and fallbacks) with seed 001's friction circle (eq. 24) on every predicted torque
// and the power term of eq. 15 replaced by the predicted battery power of each step:
//
//   P_bat = sum_j [ p_j                          motor terminal power (copper + iron + T_j w_j), as mpc-motor
//                 + P_inv,j                      inverter conduction + switching (model/inverter_loss.hpp)
//                 + (v / R - w_j) T_j + c_j (T_j - tau)^2 ]   the shaft work T_j w_j replaced by the
//                                                 wheel-centre work plus the tire's slip power at quasi-steady slip
//
// Tire slip: with the tire's initial slip stiffness C_j = p_kx1 Fz_j (PAC2002, model/tire.hpp) the slip velocity
// is w_j R - v = F_j v / C_j, so the slip power is F_j (w_j R - v) = c_j (F_j R)^2, c_j = v / (R^2 C_j) (seed 001
// eq. 44's integrand, linear tire), with F_j R = T_j - tau_j, tau_j = J a / R + f_r Fz_j R the torque that
// accelerates the wheel and overcomes its rolling-resistance moment (a from the demand: (Fx - drag - rolling) /
// m_eff). The wheel speeds are frozen over the horizon (as the prediction's
// w_e), so without this term the shaft work T_j w_j would see today's slip as a linear price and never the slip a
// torque causes.
//
// Inverter: P_inv = k0 + k1 I + k2 I^2 + (k3 + k4 I) p (inverter_loss.hpp: exact but for SVPWM's zero-sequence term,
// at most 0.06 W at 70 A for vehicle-a-inv; k0, the switching energies' offsets, is a constant and left out), I the
// stator current amplitude at the end of each predicted step (not the mean over the step: a current that flips its
// sign every step has a mean of zero, and priced on its mean the MPC once drove such a limit cycle at standstill). I =
// |i| is convex but not quadratic (and not smooth at 0): each step it is replaced by its quadratic majoriser at the
// previous plan (shifted by one step), |i| <= (|i|^2 + rho^2) / (2 rho), rho = max(|i_prev|, rho_min), exact at i_prev
// (majorise-minimise: one convex QP per step, the real-time-iteration form of an SQP); in k4 I p the amplitude is
// frozen at rho (k4 is the difference of the IGBT and diode slope resistances: a few per cent of the loss). Everything
// is then a convex quadratic in the voltages U, added to mpc-motor's Hessian and gradient block by block (each term
// touches one motor's inputs only).
//
// Friction circle: a demand beyond the box the circle leaves (with the drive limits) is cut to it before the MPC
// sees it, the yaw moment first, and flagged kSaturated, as seed 001 does; the MPC then weighs Mz as for a
// drive-limited demand (mpc.saturated_mz_priority). Solve time: docs/results-total.md (bench_mpc_motor).
#pragma once

#include <vector>

#include "alloc/mpc_motor.hpp"
#include "model/inverter_loss.hpp"

namespace ev4wd {

struct MpcTotalParams {
  bool inverter = true;    ///< the inverter term (zero anyway for a lossless power stage)
  bool tire_slip = true;   ///< the tire slip and wheel-centre work terms
  double rho_min_a = 1.0;  ///< floor of the majoriser's linearisation amplitude

  /// From StrategyContext options "total.*" (and mpc-motor's "mpc.*" into `mpc`); throws std::invalid_argument.
  static MpcTotalParams from_options(const StrategyContext& ctx, MpcMotorParams& mpc);
};

class MpcTotalStrategy final : public MpcMotorStrategy {
 public:
  explicit MpcTotalStrategy(const StrategyContext& ctx);
  MpcTotalStrategy(const StrategyContext& ctx, const MpcMotorParams& mpc, const MpcTotalParams& total);
  static constexpr std::string_view kName = "mpc-total";
  [[nodiscard]] std::string_view name() const override { return kName; }

  [[nodiscard]] const MpcTotalParams& total_params() const { return total_; }
  /// The linearisation amplitudes rho of the last step, motor j at step h at [H j + h].
  [[nodiscard]] const std::vector<double>& rho() const { return rho_; }
  /// The terms this strategy adds to mpc-motor's cost, for the voltages u (8 H) and the input of the last
  /// allocate(), evaluated directly (the currents and torques simulated step by step with each motor's discrete
  /// model, not through the condensed maps): the function whose gradient and Hessian the QP carries (tests).
  [[nodiscard]] double added_cost(const Eigen::VectorXd& u, const AllocationInput& in) const;

  /// The demand cut to the friction circle's torque box (with the drive limits), the yaw moment first, as seed 001
  /// does (effectiveness/demand_cut.hpp): flagged kSaturated, and the MPC told so, so that it keeps Mz
  /// (mpc.saturated_mz_priority) rather than trade it for Fx. Then mpc-motor's step.
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;
  [[nodiscard]] std::vector<std::pair<std::string, double>> diagnostics() const override;
  void on_reset() override;

 protected:
  void add_cost_terms(const AllocationInput& in) override;

 private:
  MpcTotalStrategy(const StrategyContext& ctx, std::pair<MpcMotorParams, MpcTotalParams> params);
  /// Slip-power coefficient c_j = v / (R^2 C_j) of wheel j at this input.
  [[nodiscard]] double slip_coefficient(const AllocationInput& in, std::size_t j) const;
  /// tau = J a / R + f_r Fz_j R: the torque wheel j's inertia takes at the acceleration the demand asks for, plus
  /// its rolling-resistance moment; the tire carries T - tau.
  [[nodiscard]] double wheel_torque_nm(const AllocationInput& in, std::size_t j) const;

  MpcTotalParams total_;
  AllocationInput cut_{};
  std::uint64_t friction_limited_steps_ = 0;
  PerWheel<InverterLossCoefficients> inv_{};
  std::vector<PmsmControlModel> models_;
  std::vector<double> rho_;
  // per-motor workspaces (2H columns of one motor), sized at construction
  std::vector<Eigen::Index> cols_;
  Eigen::MatrixXd ej_;  ///< mean currents over each step (the power term)
  Eigen::VectorXd e0j_;
  Eigen::MatrixXd gj_;  ///< currents at the step ends (the amplitude term)
  Eigen::VectorXd g0j_;
  Eigen::MatrixXd tj_;
  Eigen::VectorXd t0j_;
  Eigen::MatrixXd hj_;
  Eigen::VectorXd fj_;
  Eigen::MatrixXd tmp_;
  Eigen::VectorXd dq_;
  Eigen::VectorXd dp_;
  Eigen::VectorXd lin_;
  Eigen::VectorXd prev_;  ///< the shifted previous plan
  Eigen::VectorXd ibar_;
  Eigen::VectorXd row_;  ///< one row of a per-motor map, contiguous
  /// hj_'s leading k x k block += weight m_row' m_row for row `row` of m (zero beyond its first k entries).
  void add_rank_one(const Eigen::MatrixXd& m, Eigen::Index row, Eigen::Index k, double weight);
};

}  // namespace ev4wd

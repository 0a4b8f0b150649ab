// `mpc-motor`: seed 000's voltage-level MPC with motor models and iron losses (eqs. 13-17).
// Decision variables: the four motors' d-q voltages over the horizon, U = (u(k), ..., u(k+H-1)), 8 H of them.
// Prediction: seed 000's simplified iron-loss model of each motor (eq. 12), discretised by the matrix exponential
// with w_e frozen at the measured speed (eq. 13); outputs total Fx and Mz from the predicted torques (eq. 7).
// Cost (eq. 15): sum_h  a |y(k+h) - y_ref|^2_S + (1 - a) P(k+h) / P_s, with
//   S = diag(1 / fx_scale^2, 1 / mz_scale^2): a force error of fx_scale costs as much as power_scale of power, so
//     with a = 0.5 the MPC gives up e = (1 - a) v fx_scale^2 / (2 a P_s) of force (about 0.2 N at 50 km/h with the
//     defaults) rather than buy it with power; the speed controller's integrator takes the rest;
//   P(k+h) = 1.5 sum_j u_j(k+h-1)' (i_j(k+h-1) + i_j(k+h)) / 2, the input power over the step (quadratic in U);
//   plus a tiny input-rate term that makes the QP strictly convex.
// Constraints: seed 000's voltage boxes (eq. 16) as variable bounds; the drive's current limit i_d^2 + i_q^2 <=
// i_max^2 on every predicted current as an inscribed regular polygon (seed 000's eq. 17 boxes |i_d|, |i_q| <=
// i_max allow sqrt(2) i_max in their corners; they remain as an option), one vertex on the direction of most
// torque per ampere of eq. 12 so that the torque-optimal current reaches i_max exactly; the drive's torque limits
// at the present speed on every predicted torque; as options the voltage circle as an inscribed polygon and
// adhesion-based torque limits. A demand beyond the drive limits reaches the MPC already reduced (Mz first) by
// the shared guard (AllocationStrategy::allocate), so the tracking term never asks for more than the drives give.
// The first voltages go straight to the inverters (no FOC). When the QP fails (infeasible, iteration cap, time
// budget), the previous plan shifted by one step is applied if it meets every constraint of this step (kInaccurate);
// otherwise static-qp + FOC (kFallback). The dual active-set solver has no primal-feasible iterate to return before
// it ends.
// The step is built incrementally (MpcMotorParams::incremental): a motor's condensed maps and rows are kept while
// its w_e is bitwise unchanged, mpc-motor's Hessian and its factor likewise, so what is kept is exact (error zero).
// They are not kept over a speed tolerance: eq. 13's A = exp(F Ts) turns by Ts dw_e for a change dw_e, so a map
// frozen over dw_e moves the predicted currents by up to H Ts dw_e |i|: at 1 m/s^2 w_e changes by about 0.01 rad/s
// per step, 1.2e-5 A at 200 A after one step, 1e-7 of the current, and the error grows with every step kept, against
// the 1e-6 relative energy per cycle the answers are held to. The per-step rebuild is cheap instead (about 4 us of a
// step; docs/qp-solver.md, "The MPC step").
#pragma once

#include <vector>

#include <memory>
#include "alloc/static_qp.hpp"
#include "alloc/strategy.hpp"
#include "model/pmsm_control_model.hpp"

#include "solver/qp.hpp"
#include "solver/qp_recorder.hpp"

namespace ev4wd {

struct MpcMotorParams {
  int horizon = 6;  ///< H (seed 000: 6, from its sweep of 1..10)
  double a = 0.5;   ///< eq. 15 trade-off between tracking and power
  double fx_scale_n = 5.0;
  double mz_scale_nm = 5.0;
  double power_scale_w = 1000.0;
  /// Factor on the Mz tracking weight when the demand was cut to the drives' limits (AllocationInput::
  /// demand_saturated): the shortfall the MPC's own horizon adds (current dynamics, the polygon) goes to Fx.
  double saturated_mz_priority = 1000.0;
  double input_rate_weight = 1e-6;                    ///< per V^2, on u(k+h) - u(k+h-1) (and u(k) - last applied)
  double voltage_box_fraction = 0.70710678118654752;  ///< |u_d|, |u_q| <= fraction * Vdc / sqrt 3 (box in circle)
  int voltage_polygon_sides = 0;                      ///< 0: boxes only; else an inscribed polygon (even, >= 4)
  int current_polygon_sides = 8;    ///< the current circle as an inscribed polygon (even, >= 4); 0: eq. 17's boxes
  bool drive_torque_limits = true;  ///< T_min(w) <= T_j <= T_max(w) on every predicted torque
  bool adhesion_limits = false;     ///< |T_j| <= mu Fz_j R
  /// Seed 001's friction circle (eq. 24) on every predicted torque: |T_j| <= R sqrt(eta mu^2 Fz_j^2 - Fy_j^2) with
  /// the measured lateral force (as mpca-slip and twuo); off for mpc-motor (seed 000 has none).
  bool friction_circle = false;
  double friction_margin = 0.85;  ///< eta of eq. 24
  int max_qp_iterations = 200;
  /// Wall-clock budget of one QP solve (qp::Settings::max_time_us); a solve that spends it is answered like one out
  /// of iterations (the shifted previous plan if it meets every constraint, else static-qp) and counted
  /// (qp_time_limits). 0: none, the answer depends on the data only (the default; lockstep runs need that).
  double qp_time_budget_us = 0.0;
  /// The QP's warm-start active set: 1 the previous QP's as it was (default), 0 shifted by one step like the plan.
  int warm_active_set = 1;
  /// Build the QP incrementally: keep what is bitwise unchanged from the last step (a motor's condensed maps and
  /// rows when its w_e and alive flag are; mpc-motor's Hessian when all are and the demand's saturation flag is; the
  /// Cholesky factor of an unchanged QP Hessian) and assemble the Hessian from its structure (triangular, per motor).
  /// The same QP to rounding. 0: the reference path, every map and product rebuilt densely every step.
  bool incremental = true;

  /// From StrategyContext options "mpc.*"; throws std::invalid_argument on bad values.
  static MpcMotorParams from_options(const StrategyContext& ctx);
  /// The same for a strategy built on this MPC (mpc-total): `strategy` names it in errors, `extra_keys` are its own
  /// option keys (read by itself), and the defaults come from `defaults`.
  static MpcMotorParams from_options(const StrategyContext& ctx, std::string_view strategy,
                                     const std::vector<std::string>& extra_keys, const MpcMotorParams& defaults);
};

/// Where the last step's wall time went (MpcMotorStrategy::set_profiling), in microseconds.
struct MpcStepProfile {
  double prediction_us = 0.0;   ///< discretisation (eq. 13), condensed maps, free response, outputs (eq. 7)
  double cost_us = 0.0;         ///< H and f of eq. 15, and a derived strategy's added terms
  double constraints_us = 0.0;  ///< bounds and rows (eqs. 16-17, current polygon, torque rows)
  double warm_start_us = 0.0;   ///< the shifted plan and the warm-start active sets
  double solve_us = 0.0;        ///< qp::Solver::solve, split in solver
  double output_us = 0.0;       ///< commands, planned torques, limit flags, or the fallback
  bool maps_reused = false;     ///< every motor's maps were kept (MpcMotorParams::incremental)
  qp::PhaseTimes solver;        ///< the solve's own phases
};

/// mpc-motor's prediction, constraints, warm start and fallbacks; a strategy built on it (mpc-total) adds terms to
/// the cost through add_cost_terms(), which sees the condensed prediction. mpc-motor itself adds nothing.
class MpcMotorStrategy : public AllocationStrategy {
 public:
  explicit MpcMotorStrategy(const StrategyContext& ctx);
  MpcMotorStrategy(const StrategyContext& ctx, const MpcMotorParams& params);
  static constexpr std::string_view kName = "mpc-motor";
  [[nodiscard]] std::string_view name() const override { return kName; }
  void on_reset() override;
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;
  [[nodiscard]] bool solves() const override { return true; }
  void record_qps(const std::string& path) override;
  [[nodiscard]] std::vector<std::pair<std::string, double>> diagnostics() const override;

  [[nodiscard]] const MpcMotorParams& params() const { return params_; }
  /// Record where each step's time goes (a few clock reads per step), read by profile(); re-sets up the solver (it
  /// allocates: not inside the loop).
  void set_profiling(bool on);
  [[nodiscard]] const MpcStepProfile& profile() const { return profile_; }
  /// The QP of the last allocate() (for recording, replay and tests).
  [[nodiscard]] const qp::Problem& last_problem() const { return problem_; }
  [[nodiscard]] const qp::Solver& solver() const { return solver_; }
  /// The stator currents the last solved QP planned, (i_d, i_q) of motor j at step h (1..H) at rows 8 (h - 1) +
  /// 2 j (for tests and analysis: it allocates).
  [[nodiscard]] Eigen::VectorXd planned_currents() const;

 protected:
  /// Called by build() after mpc-motor's cost (problem_.h, problem_.f) and before the constraints; the default adds
  /// nothing. The condensed maps below are those of this step.
  virtual void add_cost_terms(const AllocationInput& /*in*/) {}
  /// The previous plan shifted by one step (its last step repeated), or false if there is none.
  bool shifted_plan(Eigen::VectorXd& out) const;
  /// Column of input (step i, motor j, axis) in U, and row of motor j's state at step i + 1 in gamma_, d_, e_mean_.
  [[nodiscard]] static Eigen::Index column(Eigen::Index step, std::size_t motor, Eigen::Index axis) {
    return 8 * step + 2 * static_cast<Eigen::Index>(motor) + axis;
  }
  [[nodiscard]] const StrategyContext& context() const { return ctx_; }
  [[nodiscard]] qp::Problem& problem() { return problem_; }
  [[nodiscard]] const Eigen::MatrixXd& torque_map() const { return torque_; }  ///< T = torque_map U + torque_offset
  [[nodiscard]] const Eigen::VectorXd& torque_offset() const { return t0_; }
  [[nodiscard]] const Eigen::MatrixXd& mean_current_map() const { return e_mean_; }  ///< Xbar = map U + offset
  [[nodiscard]] const Eigen::MatrixXd& current_map() const { return gamma_; }        ///< X = map U + offset (step ends)
  [[nodiscard]] const Eigen::VectorXd& current_offset() const { return d_; }
  [[nodiscard]] const Eigen::VectorXd& mean_current_offset() const { return e0_; }
  /// The power term's weight (1 - a) / P_s of eq. 15.
  [[nodiscard]] double power_weight() const { return (1.0 - params_.a) / params_.power_scale_w; }

 private:
  /// The condensed prediction of this step (eqs. 12-13, 7); false if every motor's maps were kept.
  bool predict(const AllocationInput& in);
  void build_cost(const AllocationInput& in, bool maps_rebuilt);
  void structured_hessian(double wf, double wm, double wp);
  void build_constraints(const AllocationInput& in);
  [[nodiscard]] qp::Settings solver_settings() const;
  [[nodiscard]] Eigen::Index rows_per_step() const;
  [[nodiscard]] Eigen::Index current_rows_per_motor() const;
  [[nodiscard]] bool meets_constraints(const Eigen::VectorXd& x);

  StrategyContext ctx_;
  MpcMotorParams params_;
  std::vector<PmsmControlModel> models_;
  StaticQpSplit fallback_;
  Eigen::Matrix<double, 2, 4> eff_;
  Eigen::Index n_ = 0;
  Eigen::Index m_ = 0;
  qp::Problem problem_;
  qp::Solver solver_;
  // condensing workspace, all sized at construction
  Eigen::MatrixXd gamma_;  ///< predicted currents X = gamma U + d   (8H x 8H)
  Eigen::VectorXd d_;
  Eigen::MatrixXd psi_;  ///< predicted outputs Y = psi U + y0     (2H x 8H)
  Eigen::VectorXd y0_;
  Eigen::MatrixXd wpsi_;  ///< psi with rows scaled by the tracking weights
  Eigen::VectorXd wres_;
  Eigen::MatrixXd torque_;  ///< predicted torques T = torque U + t0  (4H x 8H)
  Eigen::VectorXd t0_;
  Eigen::MatrixXd e_mean_;  ///< mean currents over each step Xbar = e_mean U + e0
  Eigen::VectorXd e0_;
  Eigen::MatrixXd rate_;  ///< 2 D'D of the input-rate term (constant)
  std::vector<Eigen::Matrix2d> a_pow_;
  Eigen::VectorXd warm_x_;
  std::vector<qp::ActiveState> warm_bounds_;
  std::vector<qp::ActiveState> warm_rows_;
  Eigen::Matrix<double, 8, 1> last_u_;
  bool have_last_ = false;            ///< plan_ holds a plan to shift into the warm start
  bool last_solve_ok_ = false;        ///< the solver's active sets belong to plan_
  PerWheel<double> anchor_rad_{};     ///< direction of most torque per ampere (eq. 12) of each motor, this step
  PerWheel<PmsmDiscreteModel> dm_{};  ///< each motor's discrete model (eq. 13) at cached_w_e_
  PerWheel<double> cached_w_e_{};
  PerWheel<bool> cached_alive_{};
  PerWheel<bool> motor_cached_{};  ///< the maps of motor j belong to (cached_w_e_, cached_alive_)
  PerWheel<bool> rebuilt_{};       ///< motor j's maps were rebuilt this step
  std::vector<double> face_d_;     ///< current polygon face normals of motor j at [rows per motor * j + s]
  std::vector<double> face_q_;
  Eigen::MatrixXd h_motor_;  ///< mpc-motor's Hessian (before add_cost_terms)
  Eigen::MatrixXd psi_t_;    ///< psi_ transposed (8H x 2H), contiguous columns for the structured Hessian
  bool h_motor_valid_ = false;
  bool h_motor_saturated_ = false;
  bool profiling_ = false;
  MpcStepProfile profile_;
  Eigen::VectorXd ax_;    ///< A x of a candidate plan (feasibility check)
  Eigen::VectorXd plan_;  ///< the solution applied last (optimal or shifted)
  std::uint64_t qp_failures_ = 0;
  std::uint64_t shifted_plans_ = 0;
  std::uint64_t static_fallbacks_ = 0;
  std::uint64_t iteration_caps_ = 0;
  std::uint64_t time_limits_ = 0;
  int max_iterations_seen_ = 0;
  std::unique_ptr<qp::QpRecorder> recorder_;
};

}  // namespace ev4wd

// `mpca-slip`: seed 001's model-predictive control allocation (Guo et al. 2020, eqs. 19-29) minimising tire slip
// power loss plus torque change under friction-circle torque limits, solved by C/GMRES (kmax 4) from the KKT
// start of Table II. Np = 6, dt = 10 ms, weights of Table III (alloc/mpca_slip_problem.hpp). Torque commands are
// realised by each wheel's FOC.
//
// Data flow per 1 ms control step:
//   - the tire slip estimator (eqs. 15-18, estimation/slip_estimator.hpp) runs every step on the motor feedback;
//   - every sample_time_s (10 ms) the MPC problem gets fresh data (slip stiffness and slip from the estimator,
//     loads, previous-step lateral forces, wheel speeds and their rates, T_tot = R Fx, dM) and C/GMRES makes one
//     update (or, in the reference modes, Ipopt solves the same discretised problem to convergence);
//   - between samples the free torques u~ = (T1, T2) are held and T3, T4 follow eq. 25 from the current (Fx, Mz)
//     demand, so the demand is met at 1 kHz;
//   - every command is clamped into the eq. 24 friction-circle box (margin eta) and the motor limits; what that
//     clamp removes is reported as unallocated Fx / Mz (kSaturated).
// At the friction limit (effectiveness/demand_cut.hpp, docs/results-seed001.md "mpca-slip at the friction limit"):
//   - a demand (T_tot, dM) beyond what the eq. 24 boxes can give is first limited to the nearest reachable one,
//     the yaw moment first (the allocator's degraded-mode priority): kSaturated, the rest reported unallocated;
//     the limited demand is what eq. 25 and the MPC then meet exactly (the eq. 27 box is never empty);
//   - a side whose eq. 27 box is narrower than min_optimised_box_nm is pinned: the single-step KKT point is
//     applied (collapsed_boxes) and the horizon restarts from the KKT start when the box opens (re-initialisation);
//   - when the box moves past the warm start (mu drops, loads move) the horizon is projected into the interior
//     and continued (warm_start_projections), not re-initialised; re-initialisation (kReinitialised, counted) is
//     only for a missing horizon (after a collapse or the low-speed fallback) or a failed / non-finite update;
//   - l_2's reference T_i(t0 - dt) never holds an opposite-sign split on one side (split_repairs);
//   - the MPC's eq. 24 box is the paper's (adhesion and T_max); the drives' own limits at the present speed enter
//     the command box: at every step the free torque is kept inside the present eq. 27 box of the command box
//     (nearest point), so no command leaves eq. 24 or the drive's limits and the limited demand is met exactly. Below
//   min_speed_m_s = 2 m/s or a wheel below 5 rad/s (slip ratios
// ill-defined near standstill) the strategy falls back to the redistributed pseudo-inverse split (kLowSpeedFallback)
// and re-initialises when speed returns. Non-finite input holds the last safe command (kInputRejected). No output is
// ever NaN. The horizon prediction of eq. 9 uses an exponential Euler step of the slip relaxation (stable at any
// wheel speed; mpca_slip_problem.hpp), not the paper's forward Euler, which diverges below ~31 rad/s (vehicle B) or
// ~75 rad/s (vehicle A) at C_x = 50 kN with dtau = 10 ms.
//
// Modes: kCgmres (the strategy), kIpopt (offline reference: the same problem solved to convergence by Ipopt at
// every sample and applied), kCgmresShadow (C/GMRES applied, Ipopt solved alongside from the same data to
// measure how far C/GMRES is from the optimum, step by step; diagnostics()).
#pragma once

#include <memory>

#include "alloc/mpca_slip_problem.hpp"
#include "alloc/strategy.hpp"
#include "effectiveness/eq7.hpp"
#include "estimation/slip_estimator.hpp"
#include "solver/cgmres.hpp"

namespace ev4wd {

inline constexpr int kMpcaHorizonSteps = 6;  ///< Np (Table III)
using MpcaCgmres = Cgmres<MpcaSlipProblem, kMpcaHorizonSteps>;

class MpcaIpoptReference;

struct MpcaSlipStrategyParams {
  MpcaSlipParams problem;         ///< Table III (R, d_s, J taken from the vehicle)
  CgmresSettings cgmres;          ///< T = Np dt = 60 ms, dt = 10 ms, kmax = 4
  SlipEstimatorParams estimator;  ///< geometry taken from the vehicle
  /// Below: low-speed fallback. Eq. 6's slip ratio loses its meaning near standstill: the estimator holds its
  /// denominator at 1 m/s (the plant at 0.5 m/s) and the LQR upper level is inactive below 2 m/s.
  double min_speed_m_s = 2.0;
  double min_wheel_speed_rad_s = 5.0;  ///< any wheel below (~1.5 m/s rim speed; the 1 / w_i of eq. 9): fallback
  /// Safety net: fallback when r_w C_x (1 + kappa) dtau / (J w) exceeds this. The exponential prediction step is
  /// stable for any rate (forward Euler needed < 2); above 5 rad/s even the estimator's largest stiffness (1e6 N)
  /// stays below it, so it only catches non-finite or absurd estimates.
  double max_rate_dtau = 1000.0;
  /// At the friction limit: a side whose eq. 27 box is narrower than this (N m) has its free torque pinned; the
  /// sample applies the single-step KKT point instead of a barrier optimisation (counted as collapsed_boxes).
  double min_optimised_box_nm = 1.0;
  /// l_2's reference on a side counts as an opposite-sign split when both torques exceed this and differ in sign.
  double split_tolerance_nm = 1.0;
};

/// Per-sample diagnostics of the last MPC sample (for tests and the results tool).
struct MpcaSampleInfo {
  bool sampled = false;  ///< this step was an MPC sample
  CgmresStatus cgmres_status = CgmresStatus::kNotInitialised;
  double step_scale = 1.0;
  double residual_norm = 0.0;
  bool reinitialised = false;
  bool box_collapsed = false;
  Eigen::Vector2d u_applied = Eigen::Vector2d::Zero();    ///< u~ = (T1, T2) chosen at this sample
  Eigen::Vector2d u_reference = Eigen::Vector2d::Zero();  ///< Ipopt's u~ (shadow / reference modes)
  double cost = 0.0;                                      ///< horizon cost of the applied U (discretised, with barrier)
  double cost_reference = 0.0;                            ///< horizon cost of Ipopt's U
  MpcaSlipBounds bounds;                                  ///< eqs. 24, 27 at this sample
};

class MpcaSlipStrategy final : public AllocationStrategy {
 public:
  enum class Mode { kCgmres, kIpopt, kCgmresShadow };

  MpcaSlipStrategy(const StrategyContext& ctx, Mode mode);
  MpcaSlipStrategy(const StrategyContext& ctx, Mode mode, const MpcaSlipStrategyParams& params);
  ~MpcaSlipStrategy() override;

  [[nodiscard]] std::string_view name() const override;
  void on_reset() override;
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;
  [[nodiscard]] bool solves() const override { return true; }
  [[nodiscard]] std::vector<std::pair<std::string, double>> diagnostics() const override;

  [[nodiscard]] const SlipEstimatorOutput& slip_estimate() const { return estimate_; }
  [[nodiscard]] const MpcaSampleInfo& last_sample() const { return sample_; }
  /// The eq. 24 torque box [u_min, u_max] of every wheel used for this step's final clamp.
  [[nodiscard]] const PerWheel<double>& command_max_nm() const { return cmd_max_nm_; }
  [[nodiscard]] const PerWheel<double>& command_min_nm() const { return cmd_min_nm_; }
  [[nodiscard]] const MpcaCgmres& solver() const { return solver_; }

  /// Default parameters for a vehicle (Table III, with the vehicle's R, d_s, J and geometry), then the options
  /// mpca.kmax, mpca.zeta (1/s), mpca.r_scale, mpca.q_scale (multipliers of Table III's R and Q; ablations only).
  /// Throws std::invalid_argument, naming the strategy of `mode`, for any other option.
  static MpcaSlipStrategyParams default_params(const StrategyContext& ctx, Mode mode);
  /// The registered name of the strategy in `mode` (mpca-slip, mpca-slip-ipopt, mpca-slip-shadow).
  static std::string_view name_of(Mode mode);

 private:
  struct Stats {
    std::uint64_t samples = 0;
    std::uint64_t reinitialisations = 0;
    std::uint64_t collapsed_boxes = 0;
    std::uint64_t reduced_steps = 0;
    std::uint64_t low_speed_steps = 0;
    std::uint64_t friction_violations = 0;     ///< commands outside the eq. 24 box (must stay 0)
    std::uint64_t warm_start_projections = 0;  ///< samples whose warm start was projected into the box
    std::uint64_t split_repairs = 0;           ///< sides whose opposite-sign l_2 reference was repaired
    std::uint64_t limited_steps = 0;           ///< steps whose demand was beyond the boxes (limited, Mz first)
    std::uint64_t reference_samples = 0;
    std::uint64_t reference_failures = 0;
    double gap_sum_nm = 0.0;  ///< sum over samples of max_j |u~_j - u~_j*|
    double gap_max_nm = 0.0;
    double gap_sq_sum_nm2 = 0.0;
    double cost_gap_rel_sum = 0.0;  ///< (J - J*) / |J*|
    double cost_gap_rel_max = 0.0;
    double reference_time_sum_us = 0.0;
    double reference_time_max_us = 0.0;
  };

  void initialise_horizon(double t, const MpcaSlipProblem::X& x0);
  void project_horizon(double t, const PerWheel<bool>& same_sign);
  [[nodiscard]] bool horizon_feasible() const;
  [[nodiscard]] double horizon_cost(double t, const MpcaSlipProblem::X& x0, const MpcaCgmres::Stacked& u) const;
  void adhesion_box(const AllocationInput& in, PerWheel<double>& lo, PerWheel<double>& hi) const;
  void finish(const AllocationInput& in, const PerWheel<double>& torque_nm, bool limited, AllocationOutput& out);

  Mode mode_;
  MpcaSlipStrategyParams params_;
  double ts_s_;
  int steps_per_sample_;
  WheelEffectiveness eff_;
  SlipEstimator estimator_;
  SlipEstimatorState estimator_state_;
  SlipEstimatorOutput estimate_;
  MpcaCgmres solver_;
  std::unique_ptr<MpcaIpoptReference> reference_;
  bool initialised_ = false;  ///< the horizon holds a strictly feasible warm start
  bool started_ = false;      ///< C/GMRES has run since reset() (later starts are re-initialisations)
  std::uint64_t next_sample_step_ = 0;
  bool have_previous_sample_ = false;
  bool sample_pending_ = false;
  PerWheel<double> torque_at_sample_nm_{};  ///< commands of the previous MPC sample: T_i(t0 - dt) of eq. 21
  PerWheel<double> omega_prev_{};
  PerWheel<double> vx_centre_prev_{};
  Eigen::Vector2d u_hold_ = Eigen::Vector2d::Zero();
  MpcaSampleInfo sample_;
  PerWheel<double> cmd_max_nm_{};
  PerWheel<double> cmd_min_nm_{};
  Stats stats_;
};

}  // namespace ev4wd

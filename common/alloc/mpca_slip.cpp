#include "alloc/mpca_slip.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "alloc/even.hpp"
#include "alloc/mpca_slip_reference.hpp"
#include "alloc/pseudo_inverse.hpp"
#include "effectiveness/demand_cut.hpp"
#include "solver/barrier.hpp"

namespace ev4wd {

namespace {

using X = MpcaSlipProblem::X;
using U = MpcaSlipProblem::U;

double elapsed_us(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

MpcaSlipStrategyParams MpcaSlipStrategy::default_params(const StrategyContext& ctx, Mode mode) {
  MpcaSlipStrategyParams p;
  p.problem.wheel_radius_m = ctx.vehicle.wheel_radius_m;
  p.problem.track_m = ctx.vehicle.track_m;
  p.problem.wheel_inertia_kg_m2 = ctx.vehicle.wheel_inertia_kg_m2;
  p.estimator.track_m = ctx.vehicle.track_m;
  p.estimator.lf_m = ctx.vehicle.lf_m;
  p.estimator.wheel_radius_m = ctx.vehicle.wheel_radius_m;
  p.estimator.wheel_inertia_kg_m2 = ctx.vehicle.wheel_inertia_kg_m2;
  p.cgmres.horizon_s = kMpcaHorizonSteps * 0.01;
  p.cgmres.sample_time_s = 0.01;
  p.cgmres.kmax = 4;
  // Options (ev4wd-sim --option KEY=VALUE): for diagnostics and ablations only; the defaults are Table III.
  check_options(ctx, name_of(mode), {"mpca.kmax", "mpca.r_scale", "mpca.q_scale", "mpca.zeta", "mpca.min_box_nm"});
  p.min_optimised_box_nm = option_or(ctx, "mpca.min_box_nm", p.min_optimised_box_nm);
  p.cgmres.kmax = static_cast<int>(option_or(ctx, "mpca.kmax", p.cgmres.kmax));
  p.cgmres.zeta_1_s = option_or(ctx, "mpca.zeta", p.cgmres.zeta_1_s);
  const double r_scale = option_or(ctx, "mpca.r_scale", 1.0);
  const double q_scale = option_or(ctx, "mpca.q_scale", 1.0);
  for (std::size_t w = 0; w < kWheels; ++w) {
    p.problem.r[w] *= r_scale;
    p.problem.q[w] *= q_scale;
  }
  return p;
}

MpcaSlipStrategy::MpcaSlipStrategy(const StrategyContext& ctx, Mode mode)
    : MpcaSlipStrategy(ctx, mode, default_params(ctx, mode)) {}

MpcaSlipStrategy::MpcaSlipStrategy(const StrategyContext& ctx, Mode mode, const MpcaSlipStrategyParams& params)
    : AllocationStrategy(ctx.vehicle),
      mode_(mode),
      params_(params),
      ts_s_(ctx.ts_s),
      steps_per_sample_(std::max(1, static_cast<int>(std::lround(params.cgmres.sample_time_s / ctx.ts_s)))),
      eff_(ctx.vehicle.wheel_radius_m, ctx.vehicle.track_m),
      estimator_(params.estimator),
      solver_(MpcaSlipProblem(params.problem), params.cgmres) {
  if (MpcaCgmres::validate(params.cgmres) != CgmresError::kNone ||
      !(*std::min_element(params.problem.r.begin(), params.problem.r.end()) > 0.0) ||
      !(*std::min_element(params.problem.q.begin(), params.problem.q.end()) >= 0.0)) {
    throw std::invalid_argument("mpca-slip: invalid C/GMRES settings");
  }
  if (mode_ != Mode::kCgmres) {
    reference_ = std::make_unique<MpcaIpoptReference>();
  }
  reset();
}

MpcaSlipStrategy::~MpcaSlipStrategy() = default;

std::string_view MpcaSlipStrategy::name() const {
  return name_of(mode_);
}

std::string_view MpcaSlipStrategy::name_of(Mode mode) {
  switch (mode) {
    case Mode::kIpopt:
      return "mpca-slip-ipopt";
    case Mode::kCgmresShadow:
      return "mpca-slip-shadow";
    case Mode::kCgmres:
      break;
  }
  return "mpca-slip";
}

void MpcaSlipStrategy::on_reset() {
  estimator_state_ = estimator_.initial_state();
  estimate_ = SlipEstimatorOutput{};
  initialised_ = false;
  started_ = false;
  next_sample_step_ = 0;
  have_previous_sample_ = false;
  sample_pending_ = false;
  u_hold_.setZero();
  sample_ = MpcaSampleInfo{};
  stats_ = Stats{};
}

void MpcaSlipStrategy::adhesion_box(const AllocationInput& in, PerWheel<double>& lo, PerWheel<double>& hi) const {
  // Eq. 24 (with the motor's own limits at the present speed).
  const MpcaSlipParams& p = params_.problem;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double fz = std::max(in.fz_n[w], 0.0);
    const double arg = p.friction_margin * in.mu * in.mu * fz * fz - in.fy_n[w] * in.fy_n[w];
    const double adhesion = p.wheel_radius_m * std::sqrt(std::max(arg, 0.0));
    hi[w] = std::max(0.0, std::min({p.torque_max_nm, adhesion, in.wheels[w].limits.max_nm}));
    lo[w] = std::min(0.0, std::max({p.torque_min_nm, -adhesion, in.wheels[w].limits.min_nm}));
  }
}

bool MpcaSlipStrategy::horizon_feasible() const {
  const MpcaCgmres::Stacked& u = solver_.stacked_input();
  for (int i = 0; i < kMpcaHorizonSteps; ++i) {
    if (!solver_.problem().strictly_feasible(U(u.segment<2>(2 * i)))) {
      return false;
    }
  }
  return u.allFinite();
}

void MpcaSlipStrategy::initialise_horizon(double t, const X& x0) {
  // Table II: the single-step KKT point, clamped xi inside the box, repeated over the horizon.
  const U u0 = solver_.problem().kkt_initial_input(x0);
  MpcaCgmres::Stacked stacked;
  for (int i = 0; i < kMpcaHorizonSteps; ++i) {
    stacked.segment<2>(2 * i) = u0;
  }
  solver_.set_stacked_input(t, stacked);
}

void MpcaSlipStrategy::project_horizon(double t, const PerWheel<bool>& same_sign) {
  // Into the strictly feasible interior of this sample's eq. 27 box, and on a side flagged `same_sign` into the
  // splits whose front and rear torques share the sign of the side sum (front torque between 0 and the offset;
  // that interval always meets the box, which holds a zero-torque wheel on each side).
  const MpcaSlipBounds& b = solver_.problem().bounds();
  MpcaCgmres::Stacked u = solver_.stacked_input();
  for (int k = 0; k < 2; ++k) {
    double lo = b.ut_min_nm[k];
    double hi = b.ut_max_nm[k];
    if (same_sign[static_cast<std::size_t>(k)]) {
      const double o = b.offset_nm[k];
      lo = std::max(lo, std::min(0.0, o));
      hi = std::min(hi, std::max(0.0, o));
    }
    const double margin = std::max(params_.problem.init_offset_nm, 1e-3 * (hi - lo));
    for (int i = 0; i < kMpcaHorizonSteps; ++i) {
      double& v = u[2 * i + k];
      v = lo + margin < hi - margin ? std::clamp(std::isfinite(v) ? v : 0.5 * (lo + hi), lo + margin, hi - margin)
                                    : 0.5 * (lo + hi);
    }
  }
  solver_.set_stacked_input(t, u);
}

double MpcaSlipStrategy::horizon_cost(double t, const X& x0, const MpcaCgmres::Stacked& u) const {
  const MpcaSlipProblem& pr = solver_.problem();
  const double dtau = solver_.horizon_at(t) / kMpcaHorizonSteps;
  X x = x0;
  double j = 0.0;
  for (int i = 0; i < kMpcaHorizonSteps; ++i) {
    const U ui = u.segment<2>(2 * i);
    j += pr.stage_cost(x, ui) * dtau;
    x = solver_.prediction_step(t + i * dtau, x, ui, dtau);  // eq. 32 with the exponential slip step
  }
  return j;
}

void MpcaSlipStrategy::finish(const AllocationInput& in, const PerWheel<double>& torque_nm, bool limited,
                              AllocationOutput& out) {
  PerWheel<double> t = torque_nm;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double clamped = std::clamp(t[w], cmd_min_nm_[w], cmd_max_nm_[w]);
    out.saturated[w] = std::abs(clamped - t[w]) > 1e-9 || !in.wheels[w].alive;
    t[w] = in.wheels[w].alive && std::isfinite(clamped) ? clamped : 0.0;
    if (t[w] > cmd_max_nm_[w] + 1e-9 || t[w] < cmd_min_nm_[w] - 1e-9) {
      ++stats_.friction_violations;
    }
  }
  torque_commands(t, in.wheels, out);
  const Eigen::Vector2d achieved = eff_.apply(t);
  out.fx_unallocated_n = in.fx_demand_n - achieved[0];
  out.mz_unallocated_nm = in.mz_demand_nm - achieved[1];
  if (limited || std::abs(out.fx_unallocated_n) > 1e-6 || std::abs(out.mz_unallocated_nm) > 1e-6) {
    out.status |= alloc_status::kSaturated;
  }
}

AllocationOutput MpcaSlipStrategy::allocate_checked(const AllocationInput& in) noexcept {
  AllocationOutput out;
  adhesion_box(in, cmd_min_nm_, cmd_max_nm_);
  const MpcaSlipParams& pp = params_.problem;
  // The demand the boxes can give, the yaw moment first (effectiveness/demand_cut.hpp); lost wheels give nothing.
  PerWheel<double> live_lo = cmd_min_nm_;
  PerWheel<double> live_hi = cmd_max_nm_;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (!in.wheels[w].alive) {
      live_lo[w] = live_hi[w] = 0.0;
    }
  }
  const LimitedDemand demand = limit_demand_yaw_first(in.fx_demand_n * pp.wheel_radius_m, in.mz_demand_nm, live_lo,
                                                      live_hi, pp.wheel_radius_m, pp.track_m);
  if (demand.limited) {
    ++stats_.limited_steps;
  }
  const double fx_n = demand.total_torque_nm / pp.wheel_radius_m;
  const double mz_nm = demand.yaw_moment_nm;

  // Tire slip estimator (eqs. 15-18) on the motor feedback, every control step.
  SlipEstimatorInput ei;
  ei.vx_m_s = in.vx_m_s;
  ei.vy_m_s = in.vy_m_s;
  ei.yaw_rate_rad_s = in.yaw_rate_rad_s;
  ei.steer_rad = in.steer_rad;
  for (std::size_t w = 0; w < kWheels; ++w) {
    ei.omega_rad_s[w] = in.wheels[w].omega_rad_s;
    ei.torque_nm[w] = in.wheels[w].torque_nm;
  }
  estimate_ = estimator_.step(ei, ts_s_, estimator_state_);

  bool all_alive = true;
  bool low_speed = std::abs(in.vx_m_s) < params_.min_speed_m_s;
  for (std::size_t w = 0; w < kWheels; ++w) {
    all_alive = all_alive && in.wheels[w].alive;
    low_speed =
        low_speed || std::abs(in.wheels[w].omega_rad_s) < params_.min_wheel_speed_rad_s || estimate_.wheel[w].low_speed;
    // Safety net only: the slip relaxation rate r_w C_x (1 + kappa) / (J w) of eq. 9 grows as 1 / w. The
    // exponential prediction step (mpca_slip_problem.hpp) is stable for any rate; max_rate_dtau bounds how far
    // beyond the step the slip dynamics may be (absurd stiffness estimates, w near the floor).
    const double rate = params_.problem.wheel_radius_m * estimate_.wheel[w].stiffness_n *
                        std::abs(1.0 + estimate_.wheel[w].slip) /
                        (params_.problem.wheel_inertia_kg_m2 * std::max(std::abs(in.wheels[w].omega_rad_s), 1e-3));
    const double dtau = params_.cgmres.horizon_s / kMpcaHorizonSteps;
    low_speed = low_speed || !(rate * dtau <= params_.max_rate_dtau);
  }
  sample_.sampled = false;

  if (low_speed || !all_alive) {
    // Slip ratios undefined (or a wheel lost: the two-free-torque elimination of eq. 25 needs all four):
    // the static split, and a fresh start when the MPC resumes.
    PerWheel<TorqueLimits> limits{};
    PerWheel<bool> alive{};
    for (std::size_t w = 0; w < kWheels; ++w) {
      limits[w] = TorqueLimits{cmd_max_nm_[w], cmd_min_nm_[w]};
      alive[w] = in.wheels[w].alive;
    }
    const SplitResult split = redistributed_pseudo_inverse(eff_, fx_n, mz_nm, limits, alive);
    out.status |= alloc_status::kLowSpeedFallback | (all_alive ? 0U : alloc_status::kFallback);
    initialised_ = false;
    have_previous_sample_ = false;
    next_sample_step_ = in.step;
    ++stats_.low_speed_steps;
    finish(in, split.torque_nm, demand.limited, out);
    return out;
  }

  const double total_torque_nm = demand.total_torque_nm;
  if (in.step >= next_sample_step_) {
    // One MPC sample (dt = 10 ms).
    const auto t0 = std::chrono::steady_clock::now();
    const double dt = params_.cgmres.sample_time_s;
    MpcaSlipData d;
    X x0;
    for (std::size_t w = 0; w < kWheels; ++w) {
      const SlipWheelEstimate& e = estimate_.wheel[w];
      d.slip_stiffness_n[w] = e.stiffness_n;
      d.vertical_load_n[w] = in.fz_n[w];
      d.lateral_force_n[w] = in.fy_n[w];
      d.omega_rad_s[w] = in.wheels[w].omega_rad_s;
      d.omega_dot_rad_s2[w] = have_previous_sample_ ? (in.wheels[w].omega_rad_s - omega_prev_[w]) / dt : 0.0;
      d.vx_centre_m_s[w] = e.vx_centre_m_s;
      d.ax_centre_m_s2[w] = have_previous_sample_ ? (e.vx_centre_m_s - vx_centre_prev_[w]) / dt : 0.0;
      // l_2 of eq. 21: T_i(t0 - dt), the torque commanded at the previous MPC sample (dt = 10 ms ago). Not the
      // torque of the last 1 ms step: that already carries the eq. 25 follow-up of the demand since the sample,
      // which would make l_2 pin the front torques and leave every demand change to the rear pair.
      d.torque_prev_nm[w] = have_previous_sample_ ? torque_at_sample_nm_[w] : in.wheels[w].torque_nm;
      omega_prev_[w] = in.wheels[w].omega_rad_s;
      vx_centre_prev_[w] = e.vx_centre_m_s;
      x0[static_cast<int>(w)] = e.slip;
      d.slip_linearisation[w] = e.slip;  // where the prediction's relaxation rate is linearised
    }
    d.mu = in.mu;
    d.total_torque_nm = total_torque_nm;
    d.yaw_moment_nm = mz_nm;
    // l_2 of eq. 21 smooths the optimiser's own choices; it must not keep a split with opposite signs on one side
    // (front driving, rear braking: slip power on both) that a constraint or eq. 25's follow-up of the demand
    // between samples forced. Such a reference is replaced by the nearest split of the same side sum whose
    // torques share its sign (the front torque clamped between 0 and the sum); the horizon follows below.
    PerWheel<bool> repaired{};
    for (std::size_t j = 0; j < 2; ++j) {
      const double pf = d.torque_prev_nm[j];
      const double pr = d.torque_prev_nm[j + 2];
      if (pf * pr < -params_.split_tolerance_nm * params_.split_tolerance_nm &&
          std::min(std::abs(pf), std::abs(pr)) > params_.split_tolerance_nm) {
        const double sum = pf + pr;
        d.torque_prev_nm[j] = std::clamp(pf, std::min(0.0, sum), std::max(0.0, sum));
        d.torque_prev_nm[j + 2] = sum - d.torque_prev_nm[j];
        repaired[j] = true;
        ++stats_.split_repairs;
      }
    }
    MpcaSlipProblem& problem = solver_.problem();
    problem.set_data(d);
    const double t = in.t_s;
    bool reinit = false;
    const MpcaSlipBounds& bnd = problem.bounds();
    const double width = std::min(bnd.ut_max_nm[0] - bnd.ut_min_nm[0], bnd.ut_max_nm[1] - bnd.ut_min_nm[1]);
    const bool collapsed = bnd.widened || !(width >= params_.min_optimised_box_nm);
    sample_.box_collapsed = collapsed;
    if (collapsed) {
      // At the friction limit (the demand already limited to what the boxes give, yaw moment first): a side's
      // free torque is pinned to within min_optimised_box_nm, no interior worth a barrier. The single-step KKT
      // point (Table II: exact for this separable problem, clamped into the box) is applied, and the horizon
      // restarts from a fresh KKT start once the box opens again.
      initialise_horizon(t, x0);
      initialised_ = false;
      ++stats_.collapsed_boxes;
      sample_.cgmres_status = CgmresStatus::kNotInitialised;
    } else {
      if (!initialised_) {
        // No optimised horizon to continue (first start, after a collapsed box or the low-speed fallback).
        reinit = started_;  // the first start is not a re-initialisation
        initialise_horizon(t, x0);
        initialised_ = true;
        started_ = true;
      } else if (!horizon_feasible() || repaired[0] || repaired[1]) {
        // The box moved past the warm start (mu, loads, lateral forces changed), or l_2's reference was
        // repaired: the horizon is projected into the interior (into the same-sign splits on a repaired side)
        // and continued. Log barriers need a strictly feasible start; the projection gives one without
        // discarding the horizon.
        project_horizon(t, repaired);
        ++stats_.warm_start_projections;
      }
    }
    if (!collapsed && mode_ != Mode::kIpopt) {  // (kIpopt: the reference below solves the sample)
      const CgmresInfo info = solver_.update(t, x0);
      sample_.cgmres_status = info.status;
      sample_.step_scale = info.step_scale;
      sample_.residual_norm = info.residual_norm;
      out.iterations = info.gmres_iterations;
      if (info.step_scale < 1.0) {
        ++stats_.reduced_steps;
      }
      if (info.status != CgmresStatus::kOk || !solver_.stacked_input().allFinite()) {
        reinit = true;
        initialise_horizon(t, x0);
      }
    }
    out.solve_time_us = elapsed_us(t0);
    out.solved = true;
    if (reference_ && !collapsed) {
      MpcaCgmres::Stacked u_ref = solver_.stacked_input();
      const auto t1 = std::chrono::steady_clock::now();
      const MpcaReferenceResult rr = reference_->solve(solver_, t, x0, u_ref);
      const double ref_us = elapsed_us(t1);
      ++stats_.reference_samples;
      stats_.reference_time_sum_us += ref_us;
      stats_.reference_time_max_us = std::max(stats_.reference_time_max_us, ref_us);
      if (!rr.ok) {
        ++stats_.reference_failures;
        out.status |= alloc_status::kInaccurate;
      }
      sample_.u_reference = u_ref.head<2>();
      sample_.cost_reference = horizon_cost(t, x0, u_ref);
      if (mode_ == Mode::kIpopt) {
        if (rr.ok || horizon_cost(t, x0, u_ref) < horizon_cost(t, x0, solver_.stacked_input())) {
          solver_.set_stacked_input(t, u_ref);
        }
        out.solve_time_us = ref_us + out.solve_time_us;
        out.iterations = rr.iterations;
      } else {
        const double cost = horizon_cost(t, x0, solver_.stacked_input());
        const double gap = (solver_.stacked_input().head<2>() - u_ref.head<2>()).cwiseAbs().maxCoeff();
        stats_.gap_sum_nm += gap;
        stats_.gap_sq_sum_nm2 += gap * gap;
        stats_.gap_max_nm = std::max(stats_.gap_max_nm, gap);
        const double rel = (cost - sample_.cost_reference) / std::max(std::abs(sample_.cost_reference), 1e-12);
        stats_.cost_gap_rel_sum += rel;
        stats_.cost_gap_rel_max = std::max(stats_.cost_gap_rel_max, rel);
      }
    }
    if (reinit) {
      ++stats_.reinitialisations;
      out.status |= alloc_status::kReinitialised;
    }
    sample_.reinitialised = reinit;
    u_hold_ = solver_.input();
    if (!u_hold_.allFinite()) {
      u_hold_ = problem.kkt_initial_input(X::Zero());
    }
    sample_.u_applied = u_hold_;
    sample_.cost = horizon_cost(t, x0, solver_.stacked_input());
    sample_.bounds = problem.bounds();
    sample_.sampled = true;
    sample_pending_ = true;
    ++stats_.samples;
    next_sample_step_ = in.step + static_cast<std::uint64_t>(steps_per_sample_);
  }

  // Eq. 25 with the held free torques and the present (limited) demand. Between samples the demand moves; the
  // held free torque is kept inside this step's eq. 27 box (the nearest point), so that T3, T4 stay inside
  // eq. 24 and the reachable demand is met exactly rather than clipped by the final clamp.
  const double yaw = pp.wheel_radius_m * mz_nm / pp.track_m;
  const double half = 0.5 * total_torque_nm;
  const double offset[2] = {half - yaw, half + yaw};
  PerWheel<double> torque{};
  for (std::size_t j = 0; j < 2; ++j) {
    const SideBox sb = side_box(cmd_min_nm_[j], cmd_max_nm_[j], cmd_min_nm_[j + 2], cmd_max_nm_[j + 2], offset[j]);
    // A side at its limit has lo == hi up to rounding (the limited demand puts the side sum on the boxes' sum):
    // then the single point (lo > hi by rounding must not fall back to the unclamped held torque).
    const double u =
        sb.lo <= sb.hi ? std::clamp(u_hold_[static_cast<Eigen::Index>(j)], sb.lo, sb.hi) : 0.5 * (sb.lo + sb.hi);
    torque[j] = u;
    torque[j + 2] = offset[j] - u;
  }
  finish(in, torque, demand.limited, out);
  if (sample_pending_) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      torque_at_sample_nm_[w] = out.torque_planned_nm[w];
    }
    have_previous_sample_ = true;
    sample_pending_ = false;
  }
  return out;
}

std::vector<std::pair<std::string, double>> MpcaSlipStrategy::diagnostics() const {
  const Stats& s = stats_;
  const auto n = static_cast<double>(std::max<std::uint64_t>(s.reference_samples, 1));
  std::vector<std::pair<std::string, double>> d = {
      {"mpc_samples", static_cast<double>(s.samples)},
      {"reinitialisations", static_cast<double>(s.reinitialisations)},
      {"collapsed_boxes", static_cast<double>(s.collapsed_boxes)},
      {"reduced_steps", static_cast<double>(s.reduced_steps)},
      {"low_speed_steps", static_cast<double>(s.low_speed_steps)},
      {"friction_circle_violations", static_cast<double>(s.friction_violations)},
      {"warm_start_projections", static_cast<double>(s.warm_start_projections)},
      {"split_repairs", static_cast<double>(s.split_repairs)},
      {"demand_limited_steps", static_cast<double>(s.limited_steps)},
  };
  if (mode_ != Mode::kCgmres) {
    d.emplace_back("reference_samples", static_cast<double>(s.reference_samples));
    d.emplace_back("reference_failures", static_cast<double>(s.reference_failures));
    d.emplace_back("reference_time_mean_us", s.reference_time_sum_us / n);
    d.emplace_back("reference_time_max_us", s.reference_time_max_us);
  }
  if (mode_ == Mode::kCgmresShadow) {
    d.emplace_back("gap_mean_nm", s.gap_sum_nm / n);
    d.emplace_back("gap_rms_nm", std::sqrt(s.gap_sq_sum_nm2 / n));
    d.emplace_back("gap_max_nm", s.gap_max_nm);
    d.emplace_back("cost_gap_rel_mean", s.cost_gap_rel_sum / n);
    d.emplace_back("cost_gap_rel_max", s.cost_gap_rel_max);
  }
  return d;
}

}  // namespace ev4wd

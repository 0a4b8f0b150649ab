#include "alloc/mpc_motor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "alloc/even.hpp"
#include "effectiveness/eq7.hpp"

namespace ev4wd {
namespace {

constexpr Eigen::Index kInputs = 8;  // (u_d, u_q) x 4 motors per step

/// Column of input (step i, motor j, axis) and row of state (step h = 1..H, motor j, axis) in the stacked vectors.
Eigen::Index idx(Eigen::Index step, std::size_t motor, Eigen::Index axis) {
  return kInputs * step + 2 * static_cast<Eigen::Index>(motor) + axis;
}

}  // namespace

MpcMotorStrategy::MpcMotorStrategy(const StrategyContext& ctx)
    : MpcMotorStrategy(ctx, MpcMotorParams::from_options(ctx)) {}

MpcMotorStrategy::MpcMotorStrategy(const StrategyContext& ctx, const MpcMotorParams& params)
    : AllocationStrategy(ctx.vehicle),
      ctx_(ctx),
      params_(params),
      fallback_(ctx, StaticQpParams{params.fx_scale_n, params.mz_scale_nm, 1e-6}) {
  for (std::size_t j = 0; j < kWheels; ++j) {
    models_.emplace_back(ctx.vehicle.drives[j].motor, ctx.vehicle.drives[j].inverter);
  }
  const double r = ctx.vehicle.wheel_radius_m;
  const double k = eq7_yaw_arm(r, ctx.vehicle.track_m);
  eff_ << 1.0 / r, 1.0 / r, 1.0 / r, 1.0 / r, -k, k, -k, k;  // seed 000 eq. 7
  const Eigen::Index h = params_.horizon;
  n_ = kInputs * h;
  m_ = rows_per_step() * h;
  problem_ = qp::Problem::zeros(n_, m_);
  if (solver_.setup(n_, m_, solver_settings()) != qp::Error::kOk) {
    throw std::logic_error("mpc-motor: QP setup failed");
  }
  // The voltage polygon's rows (inscribed regular polygon: |cos(t) u_d + sin(t) u_q| <= u_max cos(pi / sides)) are
  // constant.
  const int half = params_.voltage_polygon_sides / 2;
  const Eigen::Index crows = current_rows_per_motor();
  for (Eigen::Index step = 0; step < h; ++step) {
    for (std::size_t j = 0; j < kWheels; ++j) {
      const double u_max = ctx.vehicle.drives[j].inverter.u_max_v();
      Eigen::Index row = rows_per_step() * step + 4 * crows + static_cast<Eigen::Index>(j) * half;
      for (int side = 0; side < half; ++side, ++row) {
        const double t = kPi * side / half;
        problem_.a(row, idx(step, j, 0)) = std::cos(t);
        problem_.a(row, idx(step, j, 1)) = std::sin(t);
        const double apothem = u_max * std::cos(kPi / params_.voltage_polygon_sides);
        problem_.l(row) = -apothem;
        problem_.u(row) = apothem;
      }
    }
  }
  face_d_.assign(static_cast<std::size_t>(crows) * kWheels, 0.0);
  face_q_.assign(static_cast<std::size_t>(crows) * kWheels, 0.0);
  h_motor_ = Eigen::MatrixXd::Zero(n_, n_);
  psi_t_ = Eigen::MatrixXd::Zero(n_, 2 * h);
  gamma_ = Eigen::MatrixXd::Zero(n_, n_);
  d_ = Eigen::VectorXd::Zero(n_);
  psi_ = Eigen::MatrixXd::Zero(2 * h, n_);
  wpsi_ = Eigen::MatrixXd::Zero(2 * h, n_);
  wres_ = Eigen::VectorXd::Zero(2 * h);
  y0_ = Eigen::VectorXd::Zero(2 * h);
  torque_ = Eigen::MatrixXd::Zero(4 * h, n_);
  t0_ = Eigen::VectorXd::Zero(4 * h);
  e_mean_ = Eigen::MatrixXd::Zero(n_, n_);
  e0_ = Eigen::VectorXd::Zero(n_);
  a_pow_.assign(static_cast<std::size_t>(h + 1) * kWheels, Eigen::Matrix2d::Identity());
  // Input-rate term sum_h |u(h) - u(h-1)|^2 with u(-1) the last applied voltages: Hessian 2 D'D.
  Eigen::MatrixXd dmat = Eigen::MatrixXd::Identity(n_, n_);
  for (Eigen::Index i = kInputs; i < n_; ++i) {
    dmat(i, i - kInputs) = -1.0;
  }
  rate_ = 2.0 * params_.input_rate_weight * dmat.transpose() * dmat;
  warm_x_ = Eigen::VectorXd::Zero(n_);
  warm_bounds_.assign(static_cast<std::size_t>(n_), qp::ActiveState::kInactive);
  warm_rows_.assign(static_cast<std::size_t>(m_), qp::ActiveState::kInactive);
  ax_ = Eigen::VectorXd::Zero(m_);
  plan_ = Eigen::VectorXd::Zero(n_);
  reset();
}

qp::Settings MpcMotorStrategy::solver_settings() const {
  qp::Settings s;
  s.max_iterations = params_.max_qp_iterations;
  // The data are built here from checked inputs; the solver's per-solve data checks (about 3 us) are off, and the
  // result is checked for finiteness below instead.
  s.check_data = false;
  s.max_time_us = params_.qp_time_budget_us;
  s.reuse_factorisation = params_.incremental;
  s.time_phases = profiling_;
  return s;
}

void MpcMotorStrategy::set_profiling(bool on) {
  profiling_ = on;
  profile_ = MpcStepProfile{};
  if (solver_.setup(n_, m_, solver_settings()) != qp::Error::kOk) {
    throw std::logic_error("mpc-motor: QP setup failed");
  }
  solver_.set_recorder(recorder_.get());
  reset();
}

void MpcMotorStrategy::record_qps(const std::string& path) {
  recorder_ = open_qp_dump(path);
  solver_.set_recorder(recorder_.get());
}

Eigen::Index MpcMotorStrategy::current_rows_per_motor() const {
  return params_.current_polygon_sides == 0 ? 2 : params_.current_polygon_sides / 2;
}

Eigen::Index MpcMotorStrategy::rows_per_step() const {
  // per motor: current rows (2 boxes, or sides / 2 two-sided polygon rows), voltage polygon rows (sides / 2), one
  // torque row (drive limits and / or adhesion)
  const bool torque_rows = params_.drive_torque_limits || params_.adhesion_limits || params_.friction_circle;
  return 4 * (current_rows_per_motor() + params_.voltage_polygon_sides / 2 + (torque_rows ? 1 : 0));
}

std::vector<std::pair<std::string, double>> MpcMotorStrategy::diagnostics() const {
  return {{"qp_failures", static_cast<double>(qp_failures_)},
          {"qp_iteration_caps", static_cast<double>(iteration_caps_)},
          {"shifted_plans_applied", static_cast<double>(shifted_plans_)},
          {"static_fallbacks", static_cast<double>(static_fallbacks_)},
          {"qp_max_iterations_seen", static_cast<double>(max_iterations_seen_)},
          {"qp_time_limits", static_cast<double>(time_limits_)}};
}

Eigen::VectorXd MpcMotorStrategy::planned_currents() const {
  return gamma_ * plan_ + d_;
}

bool MpcMotorStrategy::shifted_plan(Eigen::VectorXd& out) const {
  if (!have_last_) {
    return false;
  }
  out.resize(n_);
  out.head(n_ - kInputs) = plan_.tail(n_ - kInputs);
  out.tail<kInputs>() = plan_.tail<kInputs>();
  return true;
}

bool MpcMotorStrategy::meets_constraints(const Eigen::VectorXd& x) {
  constexpr double kTol = 1e-6;
  for (Eigen::Index i = 0; i < n_; ++i) {
    if (x(i) < problem_.lb(i) - kTol || x(i) > problem_.ub(i) + kTol) {
      return false;
    }
  }
  ax_.noalias() = problem_.a * x;
  for (Eigen::Index r = 0; r < m_; ++r) {
    if (ax_(r) < problem_.l(r) - kTol || ax_(r) > problem_.u(r) + kTol) {
      return false;
    }
  }
  return x.allFinite();
}

void MpcMotorStrategy::on_reset() {
  have_last_ = false;
  last_solve_ok_ = false;
  plan_.setZero();
  qp_failures_ = 0;
  shifted_plans_ = 0;
  static_fallbacks_ = 0;
  iteration_caps_ = 0;
  time_limits_ = 0;
  max_iterations_seen_ = 0;
  motor_cached_.fill(false);
  h_motor_valid_ = false;
  last_u_.setZero();
  warm_x_.setZero();
  std::fill(warm_bounds_.begin(), warm_bounds_.end(), qp::ActiveState::kInactive);
  std::fill(warm_rows_.begin(), warm_rows_.end(), qp::ActiveState::kInactive);
}

bool MpcMotorStrategy::predict(const AllocationInput& in) {
  const Eigen::Index hz = params_.horizon;
  const double ts = ctx_.ts_s;
  bool any_rebuilt = false;
  // Only the blocks that can be non-zero are written: motor j's states depend on motor j's inputs of earlier steps
  // only, and everything else stays zero from construction.
  for (std::size_t j = 0; j < kWheels; ++j) {
    const double w_e = ctx_.vehicle.drives[j].motor.pole_pairs * in.wheels[j].omega_rad_s;
    const bool alive = in.wheels[j].alive;
    // The maps gamma, torque and e_mean of motor j depend on (w_e, alive) only: with both bitwise those of the last
    // step they are exactly the maps already there (standstill, a wheel at a constant speed).
    const bool same = params_.incremental && motor_cached_[j] && w_e == cached_w_e_[j] && alive == cached_alive_[j];
    rebuilt_[j] = !same;
    if (!same) {
      any_rebuilt = true;
      dm_[j] = models_[j].discretise(w_e, ts);  // eq. 13
      cached_w_e_[j] = w_e;
      cached_alive_[j] = alive;
      motor_cached_[j] = params_.incremental;
    }
    const PmsmDiscreteModel& dm = dm_[j];
    if (!same) {
      // eq. 12: T = t_i . (i_d, i_q) + t0, so on the circle |i| = i_max the most torque lies along +-t_i.
      anchor_rad_[j] = std::atan2(dm.torque_row(1), dm.torque_row(0));
      Eigen::Matrix2d* ap = &a_pow_[j * static_cast<std::size_t>(hz + 1)];
      ap[0].setIdentity();
      for (Eigen::Index p = 1; p <= hz; ++p) {
        ap[p] = dm.a * ap[p - 1];
      }
      for (Eigen::Index h = 1; h <= hz; ++h) {
        const Eigen::Index row = idx(h - 1, j, 0);
        const Eigen::Index trow = 4 * (h - 1) + static_cast<Eigen::Index>(j);
        for (Eigen::Index i = 0; i < h; ++i) {
          const Eigen::Index col = idx(i, j, 0);
          gamma_.block<2, 2>(row, col).noalias() = ap[h - 1 - i] * dm.b;
          // Predicted torque (eq. 12), zero for a lost wheel (its inverter is off).
          torque_.block<1, 2>(trow, col).noalias() =
              alive ? Eigen::RowVector2d(dm.torque_row * gamma_.block<2, 2>(row, col)) : Eigen::RowVector2d::Zero();
          // Mean current over step h: (x(h-1) + x(h)) / 2.
          e_mean_.block<2, 2>(row, col) = 0.5 * gamma_.block<2, 2>(row, col);
          if (i < h - 1) {
            e_mean_.block<2, 2>(row, col) += 0.5 * gamma_.block<2, 2>(row - kInputs, col);
          }
        }
      }
    }
    // The free response from the measured currents: x(h) = A^h x0 + sum_{i<h} A^(h-1-i) c.
    const Eigen::Vector2d x0(in.wheels[j].i_d_a, in.wheels[j].i_q_a);
    Eigen::Vector2d d = x0;
    for (Eigen::Index h = 1; h <= hz; ++h) {
      const Eigen::Vector2d prev = d;
      d = dm.a * d + dm.c;
      const Eigen::Index row = idx(h - 1, j, 0);
      d_.segment<2>(row) = d;
      const Eigen::Index trow = 4 * (h - 1) + static_cast<Eigen::Index>(j);
      t0_(trow) = alive ? dm.torque_row * d + dm.torque_offset_nm : 0.0;
      e0_.segment<2>(row) = 0.5 * (prev + d);
    }
  }
  // Outputs y(h) = M T(h) (eq. 7).
  for (Eigen::Index h = 0; h < hz; ++h) {
    if (any_rebuilt) {
      psi_.middleRows<2>(2 * h).noalias() = eff_ * torque_.middleRows<4>(4 * h);
      psi_t_.middleCols<2>(2 * h) = psi_.middleRows<2>(2 * h).transpose();
    }
    y0_.segment<2>(2 * h) = eff_ * t0_.segment<4>(4 * h);
  }
  return any_rebuilt;
}

void MpcMotorStrategy::build_cost(const AllocationInput& in, bool maps_rebuilt) {
  const Eigen::Index hz = params_.horizon;
  // Cost (eq. 15) as 0.5 U'HU + f'U.
  const double wf = params_.a / (params_.fx_scale_n * params_.fx_scale_n);
  const double wm = params_.a / (params_.mz_scale_nm * params_.mz_scale_nm) *
                    (in.demand_saturated ? params_.saturated_mz_priority : 1.0);
  const double wp = (1.0 - params_.a) / params_.power_scale_w;
  // H depends on the maps and wm only: unchanged maps and weight leave it exactly as it was.
  const bool new_h = maps_rebuilt || !h_motor_valid_ || in.demand_saturated != h_motor_saturated_;
  Eigen::MatrixXd& hm = h_motor_;
  Eigen::VectorXd& f = problem_.f;
  // Tracking: 2 Psi' S Psi and 2 Psi' S (y0 - y_ref), through a row-scaled copy of Psi (one GEMM, one GEMV).
  for (Eigen::Index h = 0; h < hz; ++h) {
    if (new_h) {
      wpsi_.row(2 * h) = (2.0 * wf) * psi_.row(2 * h);
      wpsi_.row(2 * h + 1) = (2.0 * wm) * psi_.row(2 * h + 1);
    }
    wres_(2 * h) = y0_(2 * h) - in.fx_demand_n;
    wres_(2 * h + 1) = y0_(2 * h + 1) - in.mz_demand_nm;
  }
  if (new_h && params_.incremental) {
    structured_hessian(wf, wm, wp);
  } else if (new_h) {
    hm.noalias() = psi_.transpose() * wpsi_;
    // Power: 1.5 U' (E U + e0)  ->  H += 1.5 wp (E + E'), f += 1.5 wp e0.
    hm.noalias() += (1.5 * wp) * e_mean_;
    hm.noalias() += (1.5 * wp) * e_mean_.transpose();
    hm += rate_;
  }
  if (new_h) {
    h_motor_valid_ = params_.incremental;
    h_motor_saturated_ = in.demand_saturated;
  }
  problem_.h = hm;
  f.noalias() = wpsi_.transpose() * wres_;
  f.noalias() += (1.5 * wp) * e0_;
  f.head<kInputs>() -= 2.0 * params_.input_rate_weight * last_u_;
  add_cost_terms(in);
}

// The Hessian of eq. 15 from its structure, lower triangle first and then mirrored: the outputs of step h depend on
// the inputs of steps 0..h only (tracking: rank-2 updates of the leading 8 (h + 1) columns), the mean currents of
// motor j on motor j's inputs of earlier steps only (power: the 2 x 2 blocks of E + E'), and the input-rate term
// is constant. About a quarter of the dense product's work; the same H to rounding.
void MpcMotorStrategy::structured_hessian(double wf, double wm, double wp) {
  const Eigen::Index hz = params_.horizon;
  Eigen::MatrixXd& hm = h_motor_;
  hm.triangularView<Eigen::Lower>() = rate_;
  for (Eigen::Index h = 0; h < hz; ++h) {
    const Eigen::Index k = kInputs * (h + 1);
    const auto pf = psi_t_.col(2 * h);
    const auto pm = psi_t_.col(2 * h + 1);
    for (Eigen::Index c = 0; c < k; ++c) {
      const double a = 2.0 * wf * pf(c);
      const double b = 2.0 * wm * pm(c);
      hm.col(c).segment(c, k - c) += a * pf.segment(c, k - c) + b * pm.segment(c, k - c);
    }
  }
  const double cp = 1.5 * wp;
  for (std::size_t j = 0; j < kWheels; ++j) {
    for (Eigen::Index hs = 0; hs < hz; ++hs) {
      const Eigen::Index row = idx(hs, j, 0);
      for (Eigen::Index i = 0; i < hs; ++i) {
        const Eigen::Index col = idx(i, j, 0);
        hm.block<2, 2>(row, col) += cp * e_mean_.block<2, 2>(row, col);
      }
      const Eigen::Matrix2d eb = e_mean_.block<2, 2>(row, row);
      hm(row, row) += cp * 2.0 * eb(0, 0);
      hm(row + 1, row) += cp * (eb(1, 0) + eb(0, 1));
      hm(row + 1, row + 1) += cp * 2.0 * eb(1, 1);
    }
  }
  hm.triangularView<Eigen::StrictlyUpper>() = hm.transpose();
}

void MpcMotorStrategy::build_constraints(const AllocationInput& in) {
  const Eigen::Index hz = params_.horizon;
  const Eigen::Index rps = rows_per_step();
  const Eigen::Index crows = current_rows_per_motor();
  // The current polygon's face normals of each motor (the same at every step of the horizon).
  for (std::size_t j = 0; j < kWheels; ++j) {
    if (!rebuilt_[j]) {
      continue;
    }
    for (Eigen::Index s = 0; s < crows; ++s) {
      const auto k = static_cast<std::size_t>(crows) * j + static_cast<std::size_t>(s);
      double cd = s == 0 ? 1.0 : 0.0;  // eq. 17's boxes: |i_d| <= i_max, |i_q| <= i_max
      double cq = s == 0 ? 0.0 : 1.0;
      if (params_.current_polygon_sides != 0) {
        // Inscribed regular polygon of the current circle with a vertex on the anchor: face s has its normal at
        // anchor + pi / sides + 2 pi s / sides and lies at the apothem i_max cos(pi / sides).
        const double sides = params_.current_polygon_sides;
        const double t = anchor_rad_[j] + kPi / sides + 2.0 * kPi * static_cast<double>(s) / sides;
        cd = std::cos(t);
        cq = std::sin(t);
      }
      face_d_[k] = cd;
      face_q_[k] = cq;
    }
  }
  for (Eigen::Index h = 0; h < hz; ++h) {
    const Eigen::Index base = rps * h;
    for (std::size_t j = 0; j < kWheels; ++j) {
      const bool alive = in.wheels[j].alive;
      const bool rows = rebuilt_[j];
      const double u_max = ctx_.vehicle.drives[j].inverter.u_max_v();
      const double box = alive ? params_.voltage_box_fraction * u_max : 0.0;  // lost wheel: inverter off
      const double i_max = ctx_.vehicle.drives[j].motor.i_max_a;
      const double bound = params_.current_polygon_sides != 0
                               ? i_max * std::cos(kPi / static_cast<double>(params_.current_polygon_sides))
                               : i_max;
      const Eigen::Index sd = idx(h, j, 0);
      const Eigen::Index sq = idx(h, j, 1);
      for (Eigen::Index ax = 0; ax < 2; ++ax) {
        problem_.lb(idx(h, j, ax)) = -box;
        problem_.ub(idx(h, j, ax)) = box;
      }
      for (Eigen::Index s = 0; s < crows; ++s) {
        const Eigen::Index r = base + crows * static_cast<Eigen::Index>(j) + s;
        const auto k = static_cast<std::size_t>(crows) * j + static_cast<std::size_t>(s);
        const double cd = face_d_[k];
        const double cq = face_q_[k];
        // Motor j's current at step h depends on motor j's inputs of steps 0..h only: only those entries of the
        // row are written (the rest stay zero from construction), and only when motor j's maps changed.
        if (rows) {
          for (Eigen::Index i = 0; i <= h; ++i) {
            const Eigen::Index col = idx(i, j, 0);
            problem_.a.block<1, 2>(r, col).noalias() =
                cd * gamma_.block<1, 2>(sd, col) + cq * gamma_.block<1, 2>(sq, col);
          }
        }
        const double offset = cd * d_(sd) + cq * d_(sq);
        problem_.l(r) = alive ? -bound - offset : -qp::kInf;
        problem_.u(r) = alive ? bound - offset : qp::kInf;
      }
      // The voltage polygon's rows are constant (written at construction).
      const int half = params_.voltage_polygon_sides / 2;
      if (params_.drive_torque_limits || params_.adhesion_limits || params_.friction_circle) {
        const Eigen::Index ra = base + 4 * crows + 4 * static_cast<Eigen::Index>(half) + static_cast<Eigen::Index>(j);
        const Eigen::Index trow = 4 * h + static_cast<Eigen::Index>(j);
        double t_lo = -qp::kInf;
        double t_hi = qp::kInf;
        if (params_.drive_torque_limits) {
          // The drive's torque range at the present speed (the wheel unit enforces the same, drive_limits.hpp).
          t_lo = in.wheels[j].limits.min_nm;
          t_hi = in.wheels[j].limits.max_nm;
        }
        if (params_.adhesion_limits) {
          const double t_adh = in.mu * in.fz_n[j] * ctx_.vehicle.wheel_radius_m;
          t_lo = std::max(t_lo, -t_adh);
          t_hi = std::min(t_hi, t_adh);
        }
        if (params_.friction_circle) {
          // Seed 001 eq. 24 with the measured lateral force, as mpca-slip's and twuo's boxes.
          const double fz = std::max(in.fz_n[j], 0.0);
          const double arg = params_.friction_margin * in.mu * in.mu * fz * fz - in.fy_n[j] * in.fy_n[j];
          const double t_fc = ctx_.vehicle.wheel_radius_m * std::sqrt(std::max(arg, 0.0));
          t_lo = std::max(t_lo, -t_fc);
          t_hi = std::min(t_hi, t_fc);
        }
        if (rows) {
          for (Eigen::Index i = 0; i <= h; ++i) {
            const Eigen::Index col = idx(i, j, 0);
            problem_.a.block<1, 2>(ra, col) = torque_.block<1, 2>(trow, col);
          }
        }
        problem_.l(ra) = alive ? std::min(t_lo, t_hi) - t0_(trow) : -qp::kInf;
        problem_.u(ra) = alive ? t_hi - t0_(trow) : qp::kInf;
      }
    }
  }
}

AllocationOutput MpcMotorStrategy::allocate_checked(const AllocationInput& in) noexcept {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto t = t0;
  const auto lap = [&t]() {
    const auto now = Clock::now();
    const double us = std::chrono::duration<double, std::micro>(now - t).count();
    t = now;
    return us;
  };
  AllocationOutput out;
  const bool maps_rebuilt = predict(in);
  if (profiling_) profile_.prediction_us = lap();
  build_cost(in, maps_rebuilt);
  if (profiling_) profile_.cost_us = lap();
  build_constraints(in);
  if (profiling_) profile_.constraints_us = lap();
  profile_.maps_reused = !maps_rebuilt;
  // Warm start: the plan applied last shifted by one step, its last step repeated (the candidate of the fallback
  // rule below); the active sets of the solver's last solve when it succeeded, either as they were (the previous
  // QP's active set: about 0.01 changes per QP on the WLTC against 4 for the shifted one, whose blocks each move
  // one step) or shifted by one step like the plan (seed 000's, mpc.warm_active_set = 0).
  const Eigen::Index rps = rows_per_step();
  const qp::Solution& prev = solver_.solution();
  const bool warm = have_last_;
  const bool warm_sets = warm && last_solve_ok_ && prev.x.size() == n_;
  const Eigen::Index shift_x = params_.warm_active_set == 0 ? kInputs : 0;
  const Eigen::Index shift_rows = params_.warm_active_set == 0 ? rps : 0;
  if (warm) {
    warm_x_.head(n_ - kInputs) = plan_.tail(n_ - kInputs);
    warm_x_.tail<kInputs>() = plan_.tail<kInputs>();
    for (Eigen::Index i = 0; i < n_; ++i) {
      const Eigen::Index src = i + shift_x < n_ ? i + shift_x : i;
      warm_bounds_[static_cast<std::size_t>(i)] =
          warm_sets ? prev.bound_state[static_cast<std::size_t>(src)] : qp::ActiveState::kInactive;
      warm_x_(i) = std::clamp(warm_x_(i), problem_.lb(i), problem_.ub(i));
    }
    for (Eigen::Index r = 0; r < m_; ++r) {
      const Eigen::Index src = r + shift_rows < m_ ? r + shift_rows : r;
      warm_rows_[static_cast<std::size_t>(r)] =
          warm_sets ? prev.row_state[static_cast<std::size_t>(src)] : qp::ActiveState::kInactive;
    }
  }
  if (profiling_) profile_.warm_start_us = lap();
  const qp::Error e =
      warm ? solver_.solve(problem_, qp::WarmStart{&warm_x_, warm_bounds_, warm_rows_}) : solver_.solve(problem_);
  if (profiling_) {
    profile_.solve_us = lap();
    profile_.solver = solver_.info().phases;
  }
  const qp::Status st = solver_.info().status;
  if (e == qp::Error::kOk) {
    max_iterations_seen_ = std::max(max_iterations_seen_, solver_.info().iterations);
    iteration_caps_ += st == qp::Status::kMaxIterations ? 1U : 0U;
    time_limits_ += st == qp::Status::kTimeLimit ? 1U : 0U;
  }
  last_solve_ok_ = e == qp::Error::kOk && (st == qp::Status::kSolved || st == qp::Status::kInaccurate) &&
                   solver_.solution().x.allFinite();
  bool use_plan = last_solve_ok_;
  if (last_solve_ok_) {
    plan_ = solver_.solution().x;
    out.iterations = solver_.info().iterations;
    if (st == qp::Status::kInaccurate) {
      out.status |= alloc_status::kInaccurate;
    }
  } else {
    ++qp_failures_;
    // Infeasible, out of iterations or out of time: the dual active-set method ends without a primal-feasible
    // iterate, but the previous plan shifted by one step may still meet every constraint of this step.
    if (warm && meets_constraints(warm_x_)) {
      plan_ = warm_x_;
      use_plan = true;
      ++shifted_plans_;
      out.status |= alloc_status::kInaccurate;
      out.iterations = solver_.info().iterations;
    }
  }
  if (use_plan) {
    const Eigen::VectorXd& x = plan_;
    // Step 0's rows, to tell which wheels are at a limit.
    ax_.head(rps).noalias() = problem_.a.topRows(rps) * x;
    const auto at = [](double v, double lo, double hi) {
      constexpr double kTol = 1e-6;
      return v <= lo + kTol * (1.0 + std::abs(lo)) || v >= hi - kTol * (1.0 + std::abs(hi));
    };
    const Eigen::Index crows = current_rows_per_motor();
    const int half = params_.voltage_polygon_sides / 2;
    const bool torque_rows = params_.drive_torque_limits || params_.adhesion_limits || params_.friction_circle;
    for (std::size_t j = 0; j < kWheels; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      if (in.wheels[j].alive) {
        out.commands[j] = WheelCommandIn{WheelMode::kVoltage, 0.0, x(idx(0, j, 0)), x(idx(0, j, 1))};
        out.torque_planned_nm[j] = torque_.row(jj).dot(x) + t0_(jj);
      } else {
        out.commands[j] = WheelCommandIn{};
        out.torque_planned_nm[j] = 0.0;
        continue;
      }
      last_u_.segment<2>(2 * jj) = x.segment<2>(idx(0, j, 0));
      bool limited = false;
      for (Eigen::Index ax = 0; ax < 2; ++ax) {
        const Eigen::Index i = idx(0, j, ax);
        limited = limited || at(x(i), problem_.lb(i), problem_.ub(i));
      }
      for (Eigen::Index s = 0; s < crows; ++s) {
        const Eigen::Index r = crows * jj + s;
        limited = limited || at(ax_(r), problem_.l(r), problem_.u(r));
      }
      for (Eigen::Index s = 0; s < half; ++s) {
        const Eigen::Index r = 4 * crows + jj * half + s;
        limited = limited || at(ax_(r), problem_.l(r), problem_.u(r));
      }
      if (torque_rows) {
        const Eigen::Index r = 4 * crows + 4 * half + jj;
        limited = limited || at(ax_(r), problem_.l(r), problem_.u(r));
      }
      out.saturated[j] = limited;
    }
    const Eigen::Vector2d y1 = psi_.topRows<2>() * x + y0_.head<2>();
    out.fx_unallocated_n = in.fx_demand_n - y1(0);
    out.mz_unallocated_nm = in.mz_demand_nm - y1(1);
    have_last_ = true;
  } else {
    // No plan meets this step's constraints: seed 000's static split, realised by the FOC.
    (void)fallback_.split(in, out);
    out.status |= alloc_status::kFallback;
    ++static_fallbacks_;
    have_last_ = false;
    last_u_.setZero();
  }
  if (profiling_) profile_.output_us = lap();
  out.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return out;
}

}  // namespace ev4wd

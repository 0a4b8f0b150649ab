#include "alloc/mpc_total.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "effectiveness/demand_cut.hpp"
#include "model/tire.hpp"

namespace ev4wd {

MpcTotalParams MpcTotalParams::from_options(const StrategyContext& ctx, MpcMotorParams& mpc) {
  MpcMotorParams defaults;
  defaults.friction_circle = true;  // seed 001's eq. 24
  mpc = MpcMotorParams::from_options(ctx, MpcTotalStrategy::kName,
                                     {"total.inverter", "total.tire_slip", "total.rho_min_a"}, defaults);
  MpcTotalParams p;
  p.inverter = option_or(ctx, "total.inverter", 1.0) != 0.0;
  p.tire_slip = option_or(ctx, "total.tire_slip", 1.0) != 0.0;
  p.rho_min_a = option_or(ctx, "total.rho_min_a", p.rho_min_a);
  if (!(p.rho_min_a > 0.0)) {
    throw std::invalid_argument("total.rho_min_a must be > 0");
  }
  return p;
}

namespace {
std::pair<MpcMotorParams, MpcTotalParams> params_of(const StrategyContext& ctx) {
  MpcMotorParams mpc;
  const MpcTotalParams total = MpcTotalParams::from_options(ctx, mpc);
  return {mpc, total};
}
}  // namespace

MpcTotalStrategy::MpcTotalStrategy(const StrategyContext& ctx) : MpcTotalStrategy(ctx, params_of(ctx)) {}

MpcTotalStrategy::MpcTotalStrategy(const StrategyContext& ctx, std::pair<MpcMotorParams, MpcTotalParams> params)
    : MpcTotalStrategy(ctx, params.first, params.second) {}

MpcTotalStrategy::MpcTotalStrategy(const StrategyContext& ctx, const MpcMotorParams& mpc, const MpcTotalParams& total)
    : MpcMotorStrategy(ctx, mpc), total_(total) {
  const Eigen::Index h = params().horizon;
  for (std::size_t j = 0; j < kWheels; ++j) {
    const InverterParams& inv = ctx.vehicle.drives[j].inverter;
    inv_[j] = total_.inverter ? inverter_loss_coefficients(inv.losses, inv.vdc_v) : InverterLossCoefficients{};
    models_.emplace_back(ctx.vehicle.drives[j].motor, inv);
  }
  rho_.assign(static_cast<std::size_t>(h) * kWheels, total_.rho_min_a);
  cols_.assign(static_cast<std::size_t>(2 * h), 0);
  ej_ = Eigen::MatrixXd::Zero(2 * h, 2 * h);
  e0j_ = Eigen::VectorXd::Zero(2 * h);
  gj_ = Eigen::MatrixXd::Zero(2 * h, 2 * h);
  g0j_ = Eigen::VectorXd::Zero(2 * h);
  tj_ = Eigen::MatrixXd::Zero(h, 2 * h);
  t0j_ = Eigen::VectorXd::Zero(h);
  hj_ = Eigen::MatrixXd::Zero(2 * h, 2 * h);
  fj_ = Eigen::VectorXd::Zero(2 * h);
  tmp_ = Eigen::MatrixXd::Zero(2 * h, 2 * h);
  dq_ = Eigen::VectorXd::Zero(2 * h);
  dp_ = Eigen::VectorXd::Zero(2 * h);
  lin_ = Eigen::VectorXd::Zero(h);
  prev_ = Eigen::VectorXd::Zero(8 * h);
  ibar_ = Eigen::VectorXd::Zero(2 * h);
  row_ = Eigen::VectorXd::Zero(2 * h);
}

AllocationOutput MpcTotalStrategy::allocate_checked(const AllocationInput& in) noexcept {
  if (!params().friction_circle) {
    return MpcMotorStrategy::allocate_checked(in);
  }
  // The MPC's torque rows: the drive limits and the friction circle (mpc_motor.cpp, the same eq. 24).
  PerWheel<TorqueLimits> box{};
  PerWheel<bool> alive{};
  const double r = context().vehicle.wheel_radius_m;
  for (std::size_t j = 0; j < kWheels; ++j) {
    const double fz = std::max(in.fz_n[j], 0.0);
    const double arg = params().friction_margin * in.mu * in.mu * fz * fz - in.fy_n[j] * in.fy_n[j];
    const double t_fc = r * std::sqrt(std::max(arg, 0.0));
    box[j].max_nm = std::max(0.0, std::min(in.wheels[j].limits.max_nm, t_fc));
    box[j].min_nm = std::min(0.0, std::max(in.wheels[j].limits.min_nm, -t_fc));
    alive[j] = in.wheels[j].alive;
  }
  const AttainableDemand a =
      attainable_demand(r, context().vehicle.track_m, in.fx_demand_n, in.mz_demand_nm, box, alive);
  if (!a.saturated) {
    return MpcMotorStrategy::allocate_checked(in);
  }
  ++friction_limited_steps_;
  cut_ = in;
  cut_.fx_demand_n = a.fx_n;
  cut_.mz_demand_nm = a.mz_nm;
  cut_.demand_saturated = true;
  AllocationOutput out = MpcMotorStrategy::allocate_checked(cut_);
  // What was not allocated, against the demand as it came here.
  out.fx_unallocated_n += in.fx_demand_n - a.fx_n;
  out.mz_unallocated_nm += in.mz_demand_nm - a.mz_nm;
  out.status |= alloc_status::kSaturated;
  return out;
}

void MpcTotalStrategy::on_reset() {
  MpcMotorStrategy::on_reset();
  friction_limited_steps_ = 0;
}

std::vector<std::pair<std::string, double>> MpcTotalStrategy::diagnostics() const {
  std::vector<std::pair<std::string, double>> d = MpcMotorStrategy::diagnostics();
  d.emplace_back("friction_limited_steps", static_cast<double>(friction_limited_steps_));
  return d;
}

double MpcTotalStrategy::slip_coefficient(const AllocationInput& in, std::size_t j) const {
  const VehicleParams& v = context().vehicle;
  const MagicFormulaTire tire(v.tire);
  // A wheel off the ground would make the stiffness vanish: the load is floored at 5 % of the static load.
  const double fz = std::max(in.fz_n[j], 0.05 * v.static_load_n(j));
  const double speed = std::max(std::abs(in.vx_m_s), v.low_speed_slip_floor_m_s);  // the tire's slip denominator
  return speed / (v.wheel_radius_m * v.wheel_radius_m * tire.longitudinal_stiffness_n(fz));
}

double MpcTotalStrategy::wheel_torque_nm(const AllocationInput& in, std::size_t j) const {
  // The acceleration the demand asks for: (Fx - drag - rolling) / m_eff (the motion layer's feedforward model).
  const VehicleParams& v = context().vehicle;
  const double vx = in.vx_m_s;
  const double drag = 0.5 * v.air_density_kg_m3 * v.drag_coefficient * v.frontal_area_m2 * vx * std::abs(vx);
  const double rolling =
      std::abs(vx) > 0.1 ? v.rolling_coefficient * v.mass_kg * kGravity_m_s2 * (vx > 0 ? 1 : -1) : 0.0;
  const double a = (in.fx_demand_n - drag - rolling) / v.effective_mass_kg();
  // The rolling-resistance moment f_r Fz R acts on the wheel (model/vehicle.cpp), not through the tire force.
  const double roll_nm =
      std::abs(vx) > 0.1 ? v.rolling_coefficient * std::max(in.fz_n[j], 0.0) * v.wheel_radius_m * (vx > 0 ? 1.0 : -1.0)
                         : 0.0;
  return v.wheel_inertia_kg_m2 * a / v.wheel_radius_m + roll_nm;
}

void MpcTotalStrategy::add_cost_terms(const AllocationInput& in) {
  const Eigen::Index hz = params().horizon;
  const double wp = power_weight();
  const double r = context().vehicle.wheel_radius_m;
  qp::Problem& qp = problem();
  const Eigen::MatrixXd& emap = mean_current_map();
  const Eigen::VectorXd& e0 = mean_current_offset();
  const Eigen::MatrixXd& gmap = current_map();
  const Eigen::VectorXd& g0 = current_offset();
  const Eigen::MatrixXd& tmap = torque_map();
  const Eigen::VectorXd& t0 = torque_offset();
  const bool have_prev = shifted_plan(prev_);
  for (std::size_t j = 0; j < kWheels; ++j) {
    if (!in.wheels[j].alive) {
      continue;  // inverter off, no torque: nothing to price
    }
    for (Eigen::Index i = 0; i < hz; ++i) {
      cols_[static_cast<std::size_t>(2 * i)] = column(i, j, 0);
      cols_[static_cast<std::size_t>(2 * i + 1)] = column(i, j, 1);
    }
    // Motor j's blocks of the condensed maps: its mean currents and torques depend on its own inputs only.
    for (Eigen::Index a = 0; a < 2 * hz; ++a) {
      const Eigen::Index ra = cols_[static_cast<std::size_t>(a)];
      e0j_(a) = e0(ra);
      g0j_(a) = g0(ra);
      for (Eigen::Index b = 0; b < 2 * hz; ++b) {
        ej_(a, b) = emap(ra, cols_[static_cast<std::size_t>(b)]);
        gj_(a, b) = gmap(ra, cols_[static_cast<std::size_t>(b)]);
      }
    }
    for (Eigen::Index h = 0; h < hz; ++h) {
      const Eigen::Index trow = 4 * h + static_cast<Eigen::Index>(j);
      t0j_(h) = t0(trow);
      for (Eigen::Index b = 0; b < 2 * hz; ++b) {
        tj_(h, b) = tmap(trow, cols_[static_cast<std::size_t>(b)]);
      }
    }
    // Linearisation amplitudes: the previous plan's currents at the step ends, else the measured current.
    const double i_meas = std::hypot(in.wheels[j].i_d_a, in.wheels[j].i_q_a);
    if (have_prev) {
      for (Eigen::Index a = 0; a < 2 * hz; ++a) {
        fj_(a) = prev_(cols_[static_cast<std::size_t>(a)]);
      }
      ibar_.noalias() = gj_ * fj_;
      ibar_ += g0j_;
    }
    const InverterLossCoefficients& k = inv_[j];
    for (Eigen::Index h = 0; h < hz; ++h) {
      const double amp = have_prev ? std::hypot(ibar_(2 * h), ibar_(2 * h + 1)) : i_meas;
      const double rho = std::max(amp, total_.rho_min_a);
      rho_[static_cast<std::size_t>(hz) * j + static_cast<std::size_t>(h)] = rho;
      dq_.segment<2>(2 * h).setConstant(k.k1_w_per_a / (2.0 * rho) + k.k2_w_per_a2);
      dp_.segment<2>(2 * h).setConstant(k.k3 + k.k4_per_a * rho);
    }
    // wp [ sum_h dq_h |X_h|^2 + 1.5 dp_h u_h . Xbar_h ] with X = G U + g0 (step ends), Xbar = E U + e0 (means):
    //   H += wp (2 G' Dq G + 1.5 (Dp E + E' Dp)),  f += wp (2 G' Dq g0 + 1.5 Dp e0).
    // The incremental step uses the structure: the currents and torque at the end of step h depend on the inputs of
    // steps 0..h only, so 2 G' Dq G and 2 c Tj' Tj are sums of rank-1 updates of their leading 2 (h + 1) columns
    // (about 40 % of the dense products' work; the same terms to rounding).
    const bool structured = params().incremental;
    if (structured) {
      hj_.setZero();
      for (Eigen::Index a = 0; a < 2 * hz; ++a) {
        add_rank_one(gj_, a, 2 * (a / 2 + 1), 2.0 * wp * dq_(a));
      }
    } else {
      tmp_.noalias() = dq_.asDiagonal() * gj_;
      hj_.noalias() = (2.0 * wp) * gj_.transpose() * tmp_;
    }
    tmp_.noalias() = dp_.asDiagonal() * ej_;
    hj_.noalias() += (1.5 * wp) * tmp_;
    hj_.noalias() += (1.5 * wp) * tmp_.transpose();
    fj_ = dq_.cwiseProduct(g0j_);
    ibar_.noalias() = (2.0 * wp) * gj_.transpose() * fj_;
    fj_ = ibar_ + (1.5 * wp) * dp_.cwiseProduct(e0j_);
    if (total_.tire_slip) {
      // wp sum_h [ (v / R - w_j) T_h + c_j T_h^2 ], T = Tj U + t0j:  H += 2 wp c Tj' Tj,  f += wp Tj' (lin + 2 c t0j).
      // The tire carries T - tau, tau = J a / R accelerating the wheel: c (T - tau)^2 = c T^2 - 2 c tau T + const.
      const double c = slip_coefficient(in, j);
      const double lin = in.vx_m_s / r - in.wheels[j].omega_rad_s - 2.0 * c * wheel_torque_nm(in, j);
      if (structured) {
        for (Eigen::Index h = 0; h < hz; ++h) {
          add_rank_one(tj_, h, 2 * (h + 1), 2.0 * wp * c);
        }
      } else {
        hj_.noalias() += (2.0 * wp * c) * tj_.transpose() * tj_;
      }
      lin_ = (2.0 * c) * t0j_;
      lin_.array() += lin;
      fj_.noalias() += wp * tj_.transpose() * lin_;
    }
    for (Eigen::Index a = 0; a < 2 * hz; ++a) {
      const Eigen::Index ca = cols_[static_cast<std::size_t>(a)];
      qp.f(ca) += fj_(a);
      for (Eigen::Index b = 0; b < 2 * hz; ++b) {
        qp.h(ca, cols_[static_cast<std::size_t>(b)]) += hj_(a, b);
      }
    }
  }
}

void MpcTotalStrategy::add_rank_one(const Eigen::MatrixXd& m, Eigen::Index row, Eigen::Index k, double weight) {
  row_ = m.row(row).transpose();
  for (Eigen::Index c = 0; c < k; ++c) {
    hj_.col(c).head(k) += (weight * row_(c)) * row_.head(k);
  }
}

double MpcTotalStrategy::added_cost(const Eigen::VectorXd& u, const AllocationInput& in) const {
  const Eigen::Index hz = params().horizon;
  const double wp = power_weight();
  const double r = context().vehicle.wheel_radius_m;
  const double ts = context().ts_s;
  double cost = 0.0;
  for (std::size_t j = 0; j < kWheels; ++j) {
    if (!in.wheels[j].alive) {
      continue;
    }
    const double w_e = context().vehicle.drives[j].motor.pole_pairs * in.wheels[j].omega_rad_s;
    const PmsmDiscreteModel dm = models_[j].discretise(w_e, ts);
    const InverterLossCoefficients& k = inv_[j];
    const double c = total_.tire_slip ? slip_coefficient(in, j) : 0.0;
    const double tau = total_.tire_slip ? wheel_torque_nm(in, j) : 0.0;
    const double lin = total_.tire_slip ? in.vx_m_s / r - in.wheels[j].omega_rad_s : 0.0;
    Eigen::Vector2d x(in.wheels[j].i_d_a, in.wheels[j].i_q_a);
    for (Eigen::Index h = 0; h < hz; ++h) {
      const Eigen::Vector2d uh = u.segment<2>(column(h, j, 0));
      const Eigen::Vector2d next = dm.a * x + dm.b * uh + dm.c;
      const Eigen::Vector2d ibar = 0.5 * (x + next);
      const double rho = rho_[static_cast<std::size_t>(hz) * j + static_cast<std::size_t>(h)];
      const double p = 1.5 * uh.dot(ibar);
      const double t = dm.torque_row * next + dm.torque_offset_nm;
      cost += k.k1_w_per_a * next.squaredNorm() / (2.0 * rho) + k.k2_w_per_a2 * next.squaredNorm() +
              (k.k3 + k.k4_per_a * rho) * p + lin * t + c * (t - tau) * (t - tau);
      x = next;
    }
  }
  return wp * cost;
}

}  // namespace ev4wd

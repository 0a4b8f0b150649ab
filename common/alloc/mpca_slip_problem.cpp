#include "alloc/mpca_slip_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/barrier.hpp"

namespace ev4wd {

void MpcaSlipProblem::set_data(const MpcaSlipData& data) {
  data_ = data;
  const MpcaSlipParams& p = params_;
  MpcaSlipBounds& b = bounds_;
  for (std::size_t i = 0; i < kWheels; ++i) {
    // Eq. 24.
    const double fz = data.vertical_load_n[i];
    const double arg =
        p.friction_margin * data.mu * data.mu * fz * fz - data.lateral_force_n[i] * data.lateral_force_n[i];
    const double adhesion_nm = p.wheel_radius_m * std::sqrt(std::max(arg, 0.0));
    b.u_max_nm[i] = std::min(p.torque_max_nm, adhesion_nm);
    b.u_min_nm[i] = std::max(p.torque_min_nm, -adhesion_nm);
    const double w = data.omega_rad_s[i];
    const double w_floored = std::abs(w) < p.min_wheel_speed_rad_s ? std::copysign(p.min_wheel_speed_rad_s, w) : w;
    inv_omega_[i] = 1.0 / w_floored;
    // Linearised slip relaxation rate of eq. 9, -df_i/dkappa_i (eq. 31's df) at the measured slip and the previous
    // torque, for the exponential prediction step; clamped at 0 (no stabilisation where eq. 9 is not contracting).
    const double k = data.slip_linearisation[i];
    const double df = (data.torque_prev_nm[i] - p.wheel_radius_m * data.slip_stiffness_n[i] * (2.0 * k + 1.0)) *
                          inv_omega_[i] / p.wheel_inertia_kg_m2 -
                      2.0 * data.ax_centre_m_s2[i] * inv_omega_[i] / p.wheel_radius_m * (k + 1.0);
    relaxation_rate_1_s_[i] = std::isfinite(df) ? std::max(0.0, -df) : 0.0;
  }
  gain_dtau_s_ = -1.0;  // the rates changed
  // Eqs. 25-27.
  const double half = 0.5 * data.total_torque_nm;
  const double yaw = p.wheel_radius_m * data.yaw_moment_nm / p.track_m;
  b.offset_nm = Eigen::Vector2d(half - yaw, half + yaw);
  b.widened = false;
  for (int j = 0; j < 2; ++j) {
    const std::size_t front = static_cast<std::size_t>(j);
    const std::size_t rear = front + 2;
    double hi = std::min(b.u_max_nm[front], b.offset_nm[j] - b.u_min_nm[rear]);
    double lo = std::max(b.u_min_nm[front], b.offset_nm[j] - b.u_max_nm[rear]);
    if (!(hi - lo >= p.min_box_width_nm)) {
      const double mid = 0.5 * (hi + lo);
      hi = mid + 0.5 * p.min_box_width_nm;
      lo = mid - 0.5 * p.min_box_width_nm;
      b.widened = true;
    }
    b.ut_max_nm[j] = hi;
    b.ut_min_nm[j] = lo;
  }
}

bool MpcaSlipProblem::strictly_feasible(const U& ut) const {
  return strictly_inside_box(ut[0], bounds_.ut_min_nm[0], bounds_.ut_max_nm[0]) &&
         strictly_inside_box(ut[1], bounds_.ut_min_nm[1], bounds_.ut_max_nm[1]);
}

MpcaSlipProblem::X MpcaSlipProblem::f(double, const X& x, const U& ut) const {
  const Torques t = torques(ut);
  const double rw = params_.wheel_radius_m;
  const double j = params_.wheel_inertia_kg_m2;
  X dx;
  for (int i = 0; i < 4; ++i) {
    const std::size_t w = static_cast<std::size_t>(i);
    const double k1 = x[i] + 1.0;
    // Eq. 9.
    dx[i] = (t[i] - rw * data_.slip_stiffness_n[w] * x[i]) * inv_omega_[w] / j * k1 -
            data_.ax_centre_m_s2[w] * inv_omega_[w] / rw * k1 * k1;
  }
  return dx;
}

MpcaSlipProblem::X MpcaSlipProblem::prediction_gain(double dtau) const {
  if (!params_.exponential_slip_step) return X::Ones();
  if (dtau == gain_dtau_s_) return gain_;  // C/GMRES evaluates the residual ~7 times per update at one dtau
  X d = X::Ones();
  for (int i = 0; i < 4; ++i) {
    // phi_1(-z) = (1 - exp(-z)) / z: the exact step of dkappa/dt = -s (kappa - kappa*) over dtau, as a gain on f.
    const double z = relaxation_rate_1_s_[static_cast<std::size_t>(i)] * dtau;
    if (z > 0.0) d[i] = -std::expm1(-z) / z;
  }
  gain_ = d;
  gain_dtau_s_ = dtau;
  return d;
}

MpcaSlipProblem::X MpcaSlipProblem::hx(double, const X& x, const U& ut, const X& lambda) const {
  const Torques t = torques(ut);
  const double rw = params_.wheel_radius_m;
  const double j = params_.wheel_inertia_kg_m2;
  X out;
  for (int i = 0; i < 4; ++i) {
    const std::size_t w = static_cast<std::size_t>(i);
    const double force = (t[i] - j * data_.omega_dot_rad_s2[w]) / rw;
    const double v = data_.vx_centre_m_s[w];
    const double c = data_.slip_stiffness_n[w];
    // Eq. 31: d l_1 / d kappa + lambda d f / d kappa.
    const double df = (t[i] - rw * c * (2.0 * x[i] + 1.0)) * inv_omega_[w] / j -
                      2.0 * data_.ax_centre_m_s2[w] * inv_omega_[w] / rw * (x[i] + 1.0);
    out[i] = 2.0 * params_.q[w] * v * v * x[i] * force * force + lambda[i] * df;
  }
  return out;
}

MpcaSlipProblem::U MpcaSlipProblem::hu(double, const X& x, const U& ut, const X& lambda) const {
  const Torques t = torques(ut);
  const double rw = params_.wheel_radius_m;
  const double j = params_.wheel_inertia_kg_m2;
  Torques dh_dt;
  for (int i = 0; i < 4; ++i) {
    const std::size_t w = static_cast<std::size_t>(i);
    const double vk = data_.vx_centre_m_s[w] * x[i];
    dh_dt[i] = 2.0 * params_.q[w] * vk * vk * (t[i] - j * data_.omega_dot_rad_s2[w]) / (rw * rw) +
               2.0 * params_.r[w] * (t[i] - data_.torque_prev_nm[w]) + lambda[i] * (x[i] + 1.0) * inv_omega_[w] / j;
  }
  U out;
  for (int k = 0; k < 2; ++k) {
    // Eq. 36: chain rule through eq. 26 (dT_front/du~ = 1, dT_rear/du~ = -1) plus the eq. 28-29 barrier.
    const BarrierTerm bt = quadratic_box_barrier(ut[k], bounds_.ut_min_nm[k], bounds_.ut_max_nm[k], params_.rho);
    out[k] = bt.feasible ? dh_dt[k] - dh_dt[k + 2] + bt.gradient : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

double MpcaSlipProblem::stage_cost(const X& x, const U& ut) const {
  const Torques t = torques(ut);
  const double rw = params_.wheel_radius_m;
  const double j = params_.wheel_inertia_kg_m2;
  double l = 0.0;
  for (int i = 0; i < 4; ++i) {
    const std::size_t w = static_cast<std::size_t>(i);
    const double vk = data_.vx_centre_m_s[w] * x[i];
    const double force = (t[i] - j * data_.omega_dot_rad_s2[w]) / rw;
    const double dt = t[i] - data_.torque_prev_nm[w];
    l += params_.q[w] * vk * vk * force * force + params_.r[w] * dt * dt;
  }
  for (int k = 0; k < 2; ++k) {
    l += quadratic_box_barrier(ut[k], bounds_.ut_min_nm[k], bounds_.ut_max_nm[k], params_.rho).value;
  }
  return l;
}

MpcaSlipProblem::U MpcaSlipProblem::kkt_initial_input(const X& x0) const {
  const double rw = params_.wheel_radius_m;
  const double j = params_.wheel_inertia_kg_m2;
  U out;
  for (int k = 0; k < 2; ++k) {
    const std::size_t front = static_cast<std::size_t>(k);
    const std::size_t rear = front + 2;
    // l restricted to u~_k: a_f (T_f - b_f)^2 + r_f (T_f - p_f)^2 + a_r (o - T_f - b_r)^2 + r_r (o - T_f - p_r)^2,
    // a = q (v kappa / R)^2, b = J dw/dt: stationary point of a strictly convex parabola (Table II step 1).
    const double vkf = data_.vx_centre_m_s[front] * x0[k] / rw;
    const double vkr = data_.vx_centre_m_s[rear] * x0[k + 2] / rw;
    const double af = params_.q[front] * vkf * vkf;
    const double ar = params_.q[rear] * vkr * vkr;
    const double rf = params_.r[front];
    const double rr = params_.r[rear];
    const double o = bounds_.offset_nm[k];
    const double bf = j * data_.omega_dot_rad_s2[front];
    const double br = j * data_.omega_dot_rad_s2[rear];
    const double num =
        af * bf + rf * data_.torque_prev_nm[front] + ar * (o - br) + rr * (o - data_.torque_prev_nm[rear]);
    const double unconstrained = num / (af + rf + ar + rr);
    // Table II step 2: clamp the active bound (the other multiplier is zero) — exact for a separable QP.
    const double lo = bounds_.ut_min_nm[k] + params_.init_offset_nm;
    const double hi = bounds_.ut_max_nm[k] - params_.init_offset_nm;
    out[k] = lo < hi ? std::clamp(unconstrained, lo, hi) : 0.5 * (bounds_.ut_min_nm[k] + bounds_.ut_max_nm[k]);
  }
  return out;
}

}  // namespace ev4wd

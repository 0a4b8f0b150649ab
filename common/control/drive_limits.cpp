#include "control/drive_limits.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "control/foc.hpp"
#include "model/expm.hpp"

namespace ev4wd {

namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

/// q(t) = q2 t^2 + q1 t + q0; a constraint is q(t) <= 0.
struct Quadratic {
  double q2 = 0.0;
  double q1 = 0.0;
  double q0 = 0.0;
};

/// The largest t in [0, 1] with q <= 0 on [0, t], given q(0) <= 0: the first upward crossing of zero, or 1.
double first_exit(const Quadratic& q) {
  std::array<double, 2> roots{};
  int n = 0;
  if (q.q2 == 0.0) {
    if (q.q1 != 0.0) {
      roots[n++] = -q.q0 / q.q1;
    }
  } else {
    const double disc = q.q1 * q.q1 - 4.0 * q.q2 * q.q0;
    if (disc >= 0.0) {
      const double s = -0.5 * (q.q1 + std::copysign(std::sqrt(disc), q.q1));  // no cancellation
      roots[n++] = s / q.q2;
      roots[n++] = s != 0.0 ? q.q0 / s : roots[0];
      if (roots[1] < roots[0]) {
        std::swap(roots[0], roots[1]);
      }
    }
  }
  for (int k = 0; k < n; ++k) {
    const double r = roots[k];
    if (r >= 0.0 && r <= 1.0 && 2.0 * q.q2 * r + q.q1 > 0.0) {
      return r;
    }
  }
  return 1.0;
}

/// Torque T = 1.5 pn (psi_f + (Ld - Lq) i_dt) i_qt (seed 000 eq. 11) along x(t) = xa + t xb.
Quadratic torque_along(const MotorParams& m, const Vec2& xa, const Vec2& xb) {
  const double k = 1.5 * m.pole_pairs;
  const double dl = m.ld_h - m.lq_h;
  return {k * dl * xb(0) * xb(1), k * (m.psi_f_wb * xb(1) + dl * (xa(0) * xb(1) + xb(0) * xa(1))),
          k * (m.psi_f_wb + dl * xa(0)) * xa(1)};
}

/// The exact one-step prediction (PmsmCircuit::step: ZOH in two half steps at a frozen speed), affine in the
/// voltage u: magnetising state at mid step pm + Pm u and at the end p1 + P1 u, stator current at the end
/// c1 + M1 u (i = x + (u - R x) / (Rf + R), models.md, eliminating the iron-loss currents).
struct Prediction {
  Vec2 pm;
  Mat2 pm_u;
  Vec2 p1;
  Mat2 p1_u;
  Vec2 c1;
  Mat2 c1_u;
  double torque0_nm = 0.0;
};

Prediction predict(const PmsmCircuit& c, const PmsmState& x, double omega_m_rad_s, double ts_s) {
  const double w = c.motor().pole_pairs * omega_m_rad_s;
  Mat2 f;
  Mat2 g;
  Vec2 h;
  c.linear_model(w, f, g, h);
  Mat2 a_half;
  Mat2 psi_half;
  zoh_2x2(f, 0.5 * ts_s, a_half, psi_half);
  const double rf = c.iron_resistance_ohm(w);
  const double r = c.circuit_resistance_ohm();
  Prediction p;
  p.pm_u = psi_half * g;
  p.pm = a_half * Vec2(x.i_dt_a, x.i_qt_a) + psi_half * h;
  p.p1_u = (a_half + Mat2::Identity()) * p.pm_u;
  p.p1 = a_half * p.pm + psi_half * h;
  const double kappa = rf / (rf + r);
  p.c1_u = kappa * p.p1_u + Mat2::Identity() / (rf + r);
  p.c1 = kappa * p.p1;
  p.torque0_nm = c.torque_nm(x);
  return p;
}

constexpr int kConstraints = 6;
constexpr double kHoldInside = 0.95;  ///< share of the torque limits the safe voltages aim for at most
/// Scaled violation taken as met: the rounding of a voltage cut at the circle or of a point found on a boundary.
constexpr double kSlack = 1e-12;
constexpr std::array<std::uint32_t, kConstraints> kKind = {drive_limit::kVoltage, drive_limit::kCurrent,
                                                           drive_limit::kTorque,  drive_limit::kTorque,
                                                           drive_limit::kTorque,  drive_limit::kTorque};

struct Limits {
  double u_max_v = 0.0;
  double i_max_a = 0.0;
  TorqueLimits torque;
  std::array<double, kConstraints> scale{};  ///< to compare violations of different units
};

/// Every constraint as a quadratic in t along u(t) = ua + t du: voltage circle, end-of-step current circle,
/// end-of-step torque and mean torque (Simpson's rule over 0, Ts/2, Ts, as the circuit integrates it) in range.
std::array<Quadratic, kConstraints> constraints_along(const Prediction& p, const MotorParams& m, const Limits& lim,
                                                      const Vec2& ua, const Vec2& du) {
  std::array<Quadratic, kConstraints> q{};
  q[0] = {du.squaredNorm(), 2.0 * ua.dot(du), ua.squaredNorm() - lim.u_max_v * lim.u_max_v};
  const Vec2 ia = p.c1 + p.c1_u * ua;
  const Vec2 ib = p.c1_u * du;
  q[1] = {ib.squaredNorm(), 2.0 * ia.dot(ib), ia.squaredNorm() - lim.i_max_a * lim.i_max_a};
  const Quadratic t_end = torque_along(m, p.p1 + p.p1_u * ua, p.p1_u * du);
  const Quadratic t_mid = torque_along(m, p.pm + p.pm_u * ua, p.pm_u * du);
  const Quadratic t_mean{(4.0 * t_mid.q2 + t_end.q2) / 6.0, (4.0 * t_mid.q1 + t_end.q1) / 6.0,
                         (p.torque0_nm + 4.0 * t_mid.q0 + t_end.q0) / 6.0};
  q[2] = {t_end.q2, t_end.q1, t_end.q0 - lim.torque.max_nm};
  q[3] = {-t_end.q2, -t_end.q1, lim.torque.min_nm - t_end.q0};
  q[4] = {t_mean.q2, t_mean.q1, t_mean.q0 - lim.torque.max_nm};
  q[5] = {-t_mean.q2, -t_mean.q1, lim.torque.min_nm - t_mean.q0};
  return q;
}

/// Scaled violations at u (<= 0: met) of the hardware limits (voltage, current) and of the torque limits, and
/// the bits of the limits broken.
struct Violation {
  double hardware = 0.0;
  double torque = 0.0;
  std::uint32_t broken = 0;

  [[nodiscard]] bool admissible() const { return hardware <= kSlack && torque <= kSlack; }
  /// Ranking of safe voltages: the hardware limits first (the inverter's protection), then the torque limits.
  [[nodiscard]] bool better_than(const Violation& o) const {
    const double h = std::max(hardware, kSlack);
    const double oh = std::max(o.hardware, kSlack);
    return h < oh || (h == oh && torque < o.torque);
  }
};

Violation violation_at(const Prediction& p, const MotorParams& m, const Limits& lim, const Vec2& u) {
  const std::array<Quadratic, kConstraints> q = constraints_along(p, m, lim, u, Vec2::Zero());
  Violation v;
  v.hardware = -std::numeric_limits<double>::infinity();
  v.torque = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < kConstraints; ++k) {
    double s = q[k].q0 / lim.scale[k];
    if (!(s <= kSlack)) {
      v.broken |= kKind[k];
      s = std::isnan(s) ? std::numeric_limits<double>::max() : s;
    }
    double& worst = kKind[k] == drive_limit::kTorque ? v.torque : v.hardware;
    worst = std::max(worst, s);
  }
  return v;
}

}  // namespace

LimitedVoltage limit_voltage_command(const PmsmCircuit& circuit, const PmsmState& x, double u_d_v, double u_q_v,
                                     double omega_m_rad_s, const TorqueLimits& torque, double ts_s) {
  const MotorParams& m = circuit.motor();
  Limits lim;
  lim.u_max_v = circuit.inverter().u_max_v();
  lim.i_max_a = m.i_max_a;
  lim.torque = torque;
  const double t_scale = std::max({std::abs(torque.max_nm), std::abs(torque.min_nm), 1.0});
  lim.scale = {lim.u_max_v * lim.u_max_v, lim.i_max_a * lim.i_max_a, t_scale, t_scale, t_scale, t_scale};
  const Prediction p = predict(circuit, x, omega_m_rad_s, ts_s);

  LimitedVoltage out;
  out.u_d_v = u_d_v;
  out.u_q_v = u_q_v;
  out.violated = violation_at(p, m, lim, Vec2(u_d_v, u_q_v)).broken;
  if (out.violated == 0) {
    return out;  // admissible: unchanged, bit for bit
  }
  Vec2 u_cmd(u_d_v, u_q_v);
  if (!u_cmd.allFinite()) {
    u_cmd.setZero();
  }
  (void)clamp_to_circle(u_cmd(0), u_cmd(1), lim.u_max_v);

  // Safe voltages, in order of preference: deadbeat to targets of the end-of-step state or stator current.
  const Vec2 x0(x.i_dt_a, x.i_qt_a);
  const double kt0 = 1.5 * m.pole_pairs * m.psi_f_wb;  // torque per i_qt at i_dt = 0
  // The held torque a little inside the limits: at the limit itself the hold sits on the boundary (in the
  // voltage-limited speed range on the voltage circle), where rounding alone would make it inadmissible.
  const double hold_nm = std::clamp(p.torque0_nm, kHoldInside * torque.min_nm, kHoldInside * torque.max_nm);
  const Vec2 xh(0.0, hold_nm / kt0);
  const PmsmOperatingPoint hold_ss = circuit.steady_state(xh(0), xh(1), omega_m_rad_s);
  const Eigen::PartialPivLU<Mat2> to_state(p.p1_u);
  const Eigen::PartialPivLU<Mat2> to_current(p.c1_u);
  const std::array<Vec2, 5> candidates = {
      to_state.solve(x0 + 0.5 * (xh - x0) - p.p1),                  // half-way to the held torque (as the FOC)
      to_state.solve(xh - p.p1),                                    // all the way
      to_current.solve(Vec2(hold_ss.i_d_a, hold_ss.i_q_a) - p.c1),  // its steady stator current
      to_state.solve(0.5 * x0 - p.p1),                              // half-way to zero current
      to_current.solve(-p.c1),                                      // zero stator current
  };
  Vec2 u_safe = Vec2::Zero();
  Violation best;
  best.hardware = std::numeric_limits<double>::max();
  best.torque = std::numeric_limits<double>::max();
  for (Vec2 u : candidates) {
    if (!u.allFinite()) {
      continue;
    }
    (void)clamp_to_circle(u(0), u(1), lim.u_max_v);
    const Violation v = violation_at(p, m, lim, u);
    if (v.better_than(best)) {
      best = v;
      u_safe = u;
    }
    if (v.admissible()) {
      break;
    }
  }
  if (!best.admissible()) {
    // Nothing meets every limit (the limits moved faster than the current can follow, or back-EMF is above the
    // bus): the safe voltage that best meets the hardware limits, then the torque limits.
    out.fallback = true;
    out.u_d_v = u_safe(0);
    out.u_q_v = u_safe(1);
    return out;
  }
  const Vec2 du = u_cmd - u_safe;
  double t_star = 1.0;
  for (Quadratic qk : constraints_along(p, m, lim, u_safe, du)) {
    qk.q0 = std::min(qk.q0, 0.0);  // u_safe is admissible up to kSlack: start the search from inside
    t_star = std::min(t_star, first_exit(qk));
  }
  const Vec2 u = t_star >= 1.0 ? u_cmd : Vec2(u_safe + t_star * du);
  out.u_d_v = u(0);
  out.u_q_v = u(1);
  return out;
}

TorqueCheck check_wheel_torque(const TorqueLimits& limits, double torque_nm, const TorqueCheckTolerance& tol) {
  if (!std::isfinite(torque_nm)) {
    return {0.0, true};
  }
  const double hi = limits.max_nm + tol.relative * std::abs(limits.max_nm) + tol.absolute_nm;
  const double lo = limits.min_nm - tol.relative * std::abs(limits.min_nm) - tol.absolute_nm;
  if (torque_nm > hi) {
    return {limits.max_nm, true};
  }
  if (torque_nm < lo) {
    return {limits.min_nm, true};
  }
  return {torque_nm, false};
}

}  // namespace ev4wd

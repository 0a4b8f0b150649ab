// Log-barrier helpers for the inequality constraints of seed 001 (eqs. 28-29, Hessian term of eq. 39).
//
// A constraint h(u) <= 0 enters the cost as -rho ln(-h(u)) (eq. 29). Gradient -rho h'/h, Hessian
// -rho (h'' h - h' h'^T) / h^2. The barrier is only defined where h < 0 strictly: every helper returns a
// `feasible` flag and, outside, +inf value and zero derivatives so a caller's line search can reject the point.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace ev4wd {

/// Value and derivatives of one barrier term with respect to the scalar it constrains.
struct BarrierTerm {
  double value = 0.0;
  double gradient = 0.0;
  double hessian = 0.0;
  bool feasible = true;
};

/// Box lo <= u <= hi written as one quadratic constraint, seed 001 eq. 28:
///   h = (u - c)^2 - r^2 <= 0,  c = (hi + lo) / 2,  r = (hi - lo) / 2.
[[nodiscard]] inline double box_as_quadratic_h(double u, double lo, double hi) {
  const double c = 0.5 * (hi + lo);
  const double r = 0.5 * (hi - lo);
  return (u - c) * (u - c) - r * r;
}

/// True when lo < u < hi with at least `margin` to each bound (strict interior of eq. 28).
[[nodiscard]] inline bool strictly_inside_box(double u, double lo, double hi, double margin = 0.0) {
  return u > lo + margin && u < hi - margin;
}

/// -rho ln(-h) with h from eq. 28 (one term of eq. 29). Hessian matches eq. 39: -2 rho (h - 2 (u - c)^2) / h^2.
[[nodiscard]] inline BarrierTerm quadratic_box_barrier(double u, double lo, double hi, double rho) {
  const double c = 0.5 * (hi + lo);
  const double h = box_as_quadratic_h(u, lo, hi);
  if (!(h < 0.0)) {
    return {std::numeric_limits<double>::infinity(), 0.0, 0.0, false};
  }
  const double dh = 2.0 * (u - c);
  return {-rho * std::log(-h), -rho * dh / h, -rho * (2.0 * h - dh * dh) / (h * h), true};
}

/// The classical two-sided form -rho [ln(u - lo) + ln(hi - u)] (same feasible set as eq. 28).
[[nodiscard]] inline BarrierTerm two_sided_box_barrier(double u, double lo, double hi, double rho) {
  const double a = u - lo;
  const double b = hi - u;
  if (!(a > 0.0 && b > 0.0)) {
    return {std::numeric_limits<double>::infinity(), 0.0, 0.0, false};
  }
  return {-rho * (std::log(a) + std::log(b)), -rho * (1.0 / a - 1.0 / b), rho * (1.0 / (a * a) + 1.0 / (b * b)), true};
}

/// Circle ||v - centre||^2 <= radius^2 (e.g. the friction circle Fx^2 + Fy^2 <= (eta mu Fz)^2 of eq. 24).
struct CircleBarrier2 {
  double value = 0.0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();
  bool feasible = true;
};

[[nodiscard]] inline double circle_h(const Eigen::Vector2d& v, const Eigen::Vector2d& centre, double radius) {
  return (v - centre).squaredNorm() - radius * radius;
}

[[nodiscard]] inline bool strictly_inside_circle(const Eigen::Vector2d& v, const Eigen::Vector2d& centre,
                                                 double radius) {
  return circle_h(v, centre, radius) < 0.0;
}

[[nodiscard]] inline CircleBarrier2 circle_barrier(const Eigen::Vector2d& v, const Eigen::Vector2d& centre,
                                                   double radius, double rho) {
  CircleBarrier2 out;
  const double h = circle_h(v, centre, radius);
  if (!(h < 0.0)) {
    out.value = std::numeric_limits<double>::infinity();
    out.feasible = false;
    return out;
  }
  const Eigen::Vector2d dh = 2.0 * (v - centre);
  out.value = -rho * std::log(-h);
  out.gradient = -rho * dh / h;
  out.hessian = -rho * (2.0 * h * Eigen::Matrix2d::Identity() - dh * dh.transpose()) / (h * h);
  return out;
}

}  // namespace ev4wd

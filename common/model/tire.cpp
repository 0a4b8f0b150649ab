#include "model/tire.hpp"

#include <algorithm>
#include <cmath>

namespace ev4wd {
namespace {

/// The Magic Formula D sin(C atan(B x - E (B x - atan(B x)))).
double magic(double b, double c, double d, double e, double x) {
  const double bx = b * x;
  return d * std::sin(c * std::atan(bx - e * (bx - std::atan(bx))));
}

/// Weighting function cos(C atan(B x - E (B x - atan(B x)))) of the combined-slip formulas.
double weight(double b, double c, double e, double x) {
  const double bx = b * x;
  return std::cos(c * std::atan(bx - e * (bx - std::atan(bx))));
}

}  // namespace

double MagicFormulaTire::pure_longitudinal_n(double kappa, double fz_n, double mu) const {
  if (fz_n <= 0.0) {
    return 0.0;
  }
  const double d = mu * p_.p_dx1 * fz_n;
  const double k = p_.p_kx1 * fz_n;  // slope kept when mu changes (lambda_mu scales the peak only)
  const double b = k / (p_.p_cx1 * d);
  // Zero-slip offsets dropped: the data set's shifts S_hx = p_hx1 and S_vx = p_vx1 Fz give a 75 N force at zero
  // slip, which makes a parked car creep and lets a tire return energy (negative slip power). Without them the
  // curve passes through the origin with the data set's peak D and slope K.
  return magic(b, p_.p_cx1, d, p_.p_ex1, kappa);
}

double MagicFormulaTire::pure_longitudinal_slope_n(double kappa, double fz_n, double mu) const {
  if (fz_n <= 0.0) {
    return 0.0;
  }
  const double x = kappa;
  const double c = p_.p_cx1;
  const double d = mu * p_.p_dx1 * fz_n;
  const double b = p_.p_kx1 * fz_n / (c * d);
  const double e = p_.p_ex1;
  const double bx = b * x;
  const double phi = bx - e * (bx - std::atan(bx));
  const double dphi = b - e * (b - b / (1.0 + bx * bx));
  return d * std::cos(c * std::atan(phi)) * c / (1.0 + phi * phi) * dphi;
}

double MagicFormulaTire::pure_lateral_n(double alpha_rad, double fz_n, double mu) const {
  if (fz_n <= 0.0) {
    return 0.0;
  }
  const double d = mu * p_.p_dy1 * fz_n;
  const double k = p_.p_ky1 * fz_n;  // negative: the force opposes the slip angle
  const double b = k / (p_.p_cy1 * d);
  return magic(b, p_.p_cy1, d, p_.p_ey1, alpha_rad);
}

double MagicFormulaTire::cornering_stiffness_n_rad(double fz_n) const {
  return std::abs(p_.p_ky1) * fz_n;
}

TireForces MagicFormulaTire::forces(double kappa, double alpha_rad, double fz_n, double mu) const {
  if (fz_n <= 0.0) {
    return {};
  }
  const double f0x = pure_longitudinal_n(kappa, fz_n, mu);
  const double f0y = pure_lateral_n(alpha_rad, fz_n, mu);
  // Combined slip, PAC2002 form with the data set's own slip convention s = -kappa.
  const double s = -kappa;
  // Fx reduced by side slip.
  const double bxa = p_.r_bx1 * std::cos(std::atan(p_.r_bx2 * s));
  const double gx = weight(bxa, p_.r_cx1, p_.r_ex1, alpha_rad + p_.r_hx1) / weight(bxa, p_.r_cx1, p_.r_ex1, p_.r_hx1);
  // Fy reduced by longitudinal slip, plus the slip-induced side force S_vyk.
  const double byk = p_.r_by1 * std::cos(std::atan(p_.r_by2 * (alpha_rad - p_.r_by3)));
  const double gy = weight(byk, p_.r_cy1, p_.r_ey1, s + p_.r_hy1) / weight(byk, p_.r_cy1, p_.r_ey1, p_.r_hy1);
  const double mu_y = mu * p_.p_dy1;
  const double d_vyk = mu_y * fz_n * p_.r_vy1 * std::cos(std::atan(p_.r_vy4 * alpha_rad));
  const double s_vyk = d_vyk * std::sin(p_.r_vy5 * std::atan(p_.r_vy6 * s));
  return TireForces{f0x * std::max(gx, 0.0), f0y * std::max(gy, 0.0) + s_vyk};
}

}  // namespace ev4wd

// Magic Formula tire with combined slip (PAC2002 subset, camber 0, all scaling factors 1 except road adhesion).
// Parameters: the "ADAMS handbook" set used by the CommonRoad vehicle models (reference parameters.md).
// Conventions here (ISO-like): slip ratio kappa = (R w - v_x) / |v_x| (positive when driving), slip angle
// alpha = atan(v_y / |v_x|) of the wheel centre in the wheel frame, forces in the wheel frame, Fy opposing alpha.
// The parameter set was fitted in CommonRoad's conventions (s = -kappa, p_ky1 < 0): converted where used below.
// One deliberate change: the longitudinal curve passes through zero force at zero slip (the data set's small
// shifts p_hx1, p_vx1 are not applied: they would make a parked car creep and let a tire return energy). With camber 0
// the lateral shifts vanish anyway.
#pragma once

namespace ev4wd {

struct TireParams {
  // longitudinal (pure slip)
  double p_cx1 = 1.6411;
  double p_dx1 = 1.1739;
  double p_ex1 = 0.46403;
  double p_kx1 = 22.303;
  double p_hx1 = 0.0012297;
  double p_vx1 = -8.8098e-6;
  // longitudinal (combined)
  double r_bx1 = 13.276;
  double r_bx2 = -13.778;
  double r_cx1 = 1.2568;
  double r_ex1 = 0.65225;
  double r_hx1 = 0.0050722;
  // lateral (pure slip, camber 0)
  double p_cy1 = 1.3507;
  double p_dy1 = 1.0489;
  double p_ey1 = -0.0074722;
  double p_ky1 = -21.92;
  // lateral (combined)
  double r_by1 = 7.1433;
  double r_by2 = 9.1916;
  double r_by3 = -0.027856;
  double r_cy1 = 1.0719;
  double r_ey1 = -0.27572;
  double r_hy1 = 5.7448e-6;
  double r_vy1 = -0.027825;
  double r_vy4 = 12.12;
  double r_vy5 = 1.9;
  double r_vy6 = -10.704;
};

struct TireForces {
  double fx_n = 0.0;  ///< longitudinal, wheel frame
  double fy_n = 0.0;  ///< lateral, wheel frame
};

class MagicFormulaTire {
 public:
  explicit MagicFormulaTire(const TireParams& p) : p_(p) {}

  /// Pure longitudinal force F0x(kappa). `mu` scales the peak (lambda_mu; 1 = the data set's road).
  [[nodiscard]] double pure_longitudinal_n(double kappa, double fz_n, double mu) const;
  /// d F0x / d kappa (analytic), for the implicit wheel-spin step.
  [[nodiscard]] double pure_longitudinal_slope_n(double kappa, double fz_n, double mu) const;
  /// Pure lateral force F0y(alpha).
  [[nodiscard]] double pure_lateral_n(double alpha_rad, double fz_n, double mu) const;
  /// Combined slip forces.
  [[nodiscard]] TireForces forces(double kappa, double alpha_rad, double fz_n, double mu) const;

  /// Initial slopes: dFx/dkappa = p_kx1 Fz and dFy/dalpha = |p_ky1| Fz (PAC2002 with lambda = 1).
  [[nodiscard]] double longitudinal_stiffness_n(double fz_n) const { return p_.p_kx1 * fz_n; }
  [[nodiscard]] double cornering_stiffness_n_rad(double fz_n) const;
  [[nodiscard]] const TireParams& params() const { return p_; }

 private:
  TireParams p_;
};

}  // namespace ev4wd

// Power-stage losses of a two-level three-phase voltage-source inverter (six IGBTs with anti-parallel diodes)
// modulated by space-vector PWM, for sinusoidal phase currents.
//
// The method of Infineon's application note AN2008-03 "IGBT Power Losses Calculation Using the Data-Sheet
// Parameters" (D. Graovac, M. Puerschel, 2009): per device, the instantaneous loss averaged over a fundamental
// period, with the linearised forward characteristics v_CE = V_CE0 + r_CE i, v_F = V_F0 + r_F i and the
// datasheet's switching energies per pulse. Phase current i = I sin(theta) (I the peak, theta from 0 to pi the half
// period in which one switch position's IGBT and the opposite diode carry it), phase voltage angle theta + phi, upper
// switch duty d(theta) = (1 + M sin(theta + phi) + z(theta + phi)) / 2, M = U / (V_dc / 2) the modulation index
// (U the peak phase voltage). z is SVPWM's zero sequence, the min-max injection z(x) = (M / 2) mid(x) with mid(x)
// the middle of sin(x), sin(x - 2 pi / 3), sin(x + 2 pi / 3): the duty stays in [0, 1] up to M = 2 / sqrt 3 (the
// voltage circle V_dc / sqrt 3 the drives modulate to).
//
//   P_cond,T = V_CE0 I (1 / (2 pi) + M cos(phi) / 8) + r_CE I^2 (1 / 8 + M cos(phi) / (3 pi) + M Q(phi) / (8 pi))
//   P_cond,D = V_F0  I (1 / (2 pi) - M cos(phi) / 8) + r_F  I^2 (1 / 8 - M cos(phi) / (3 pi) - M Q(phi) / (8 pi))
//
// The first terms are AN2008-03's sinusoidal-PWM closed forms. The zero sequence contributes only through its odd
// harmonics of order 3 (2 k + 1), which are orthogonal to sin(theta) over the half period: the V_0 terms are those
// of sinusoidal PWM exactly, and the r terms gain M Q(phi) / (8 pi) with
//   Q(phi) = int_0^pi sin^2(theta) mid(theta + phi) d theta = -4 sum_n b_n cos(n phi) / (n (n^2 - 4)),
//   b_n = (6 / pi) [sin((n - 1) pi / 6) / (n - 1) - sin((n + 1) pi / 6) / (n + 1)],  n = 3, 9, 15, ...
// (b_n the sine series of mid; the terms fall as n^-5, 40 of them leave less than 1e-12). Every device loss is the
// average of a non-negative integrand as long as 0 <= d <= 1, that is M <= 2 / sqrt 3: beyond it the input is
// refused (evaluated at M = 2 / sqrt 3 and flagged), so no loss is ever negative.
//
// Switching: the datasheet's curves E_on + E_off (IGBT) and E_rec (diode) against current, per pulse at the
// reference voltage, as E(i) = a + b i + c i^2, scaled to the DC voltage as (V_dc / V_ref)^k_v. A device switches
// once per PWM period at the present current while it carries the current (half the fundamental period):
//   P_sw = f_sw (V_dc / V_ref)^k_v (1 / (2 pi)) int_0^pi E(I sin theta) d theta
//        = f_sw (V_dc / V_ref)^k_v (a / 2 + b I / pi + c I^2 / 4)
// The linear model E = E_ref i / I_ref (a = c = 0, k_v = 1) is AN2008-03's. The offset a is an energy lost at every
// pulse whatever the current: the inverter loses 3 f_sw (a_T + a_D) while it modulates, also at zero current.
//
// Conduction parameters at a junction temperature: linear between the datasheet's 25 C and 150 C columns when both
// are given (no thermal model: the temperature is a parameter).
//
// The inverter loses 6 (P_cond,T + P_cond,D + P_sw,T + P_sw,D). Regeneration (cos phi < 0) is covered by the same
// forms: the diodes then carry the larger share. With amplitude-invariant d-q quantities, I = |i_dq|, U = |u_dq| and
// the terminal power p = 1.5 U I cos(phi), so I M cos(phi) = 4 p / (3 V_dc) and, but for the zero-sequence term,
//   P_inv = k0 + k1 I + k2 I^2 + (k3 + k4 I) p
// exactly (InverterLossCoefficients), the form the allocation cost and the Ipopt bound use. The zero-sequence term
// they leave out is 6 (r_CE - r_F) I^2 M Q(phi) / (8 pi), at most 6 |r_CE - r_F| I^2 (2 / sqrt 3) 0.1101 / (8 pi)
// (|Q| <= 0.1101, its largest value 0.110042 at cos(3 phi) = 1): 0.06 W at 70 A for vehicle-a-inv's module
// (r_CE - r_F = 0.4 mOhm) (InverterLossCoefficients::zero_sequence_bound_w).
#pragma once

namespace ev4wd {

/// Switching energy per pulse against current, at the reference voltage: E(i) = a + b i + c i^2.
struct SwitchingEnergy {
  double a_j = 0.0;
  double b_j_per_a = 0.0;
  double c_j_per_a2 = 0.0;
  [[nodiscard]] double at(double i_a) const { return a_j + (b_j_per_a + c_j_per_a2 * i_a) * i_a; }
  [[nodiscard]] bool zero() const { return a_j == 0.0 && b_j_per_a == 0.0 && c_j_per_a2 == 0.0; }
};

/// The linearised forward characteristics of one switch position (IGBT and anti-parallel diode) at one temperature.
struct ForwardCharacteristics {
  double v_ce0_v = 0.0;   ///< IGBT threshold
  double r_ce_ohm = 0.0;  ///< IGBT slope resistance
  double v_f0_v = 0.0;    ///< diode threshold
  double r_f_ohm = 0.0;   ///< diode slope resistance
};

/// Device parameters of one switch position; all six are equal. Zeros: lossless.
struct InverterLossParams {
  static constexpr double kHotC = 150.0;  ///< the temperature of `hot` (the datasheet's Tvj op column)
  static constexpr double kColdC = 25.0;  ///< the temperature of `cold`, when given
  ForwardCharacteristics hot{};           ///< at kHotC
  ForwardCharacteristics cold{};          ///< at kColdC; used only when has_cold
  bool has_cold = false;
  double junction_temperature_c = kHotC;  ///< in [kColdC, kHotC] when has_cold; else kHotC
  SwitchingEnergy igbt{};                 ///< E_on + E_off per pulse at ref_voltage_v
  SwitchingEnergy diode{};                ///< E_rec per pulse at ref_voltage_v
  double ref_voltage_v = 1.0;             ///< the switching energies' test voltage
  double voltage_exponent = 1.0;          ///< k_v: energies scale as (V_dc / V_ref)^k_v
  double rated_current_a = 0.0;           ///< E(i) is >= 0 and non-decreasing on [0, rated] (checked on load)
  double f_sw_hz = 0.0;                   ///< switching frequency

  /// The forward characteristics at junction_temperature_c (linear between the two columns).
  [[nodiscard]] ForwardCharacteristics conduction() const;

  [[nodiscard]] bool lossless() const {
    return hot.v_ce0_v == 0.0 && hot.r_ce_ohm == 0.0 && hot.v_f0_v == 0.0 && hot.r_f_ohm == 0.0 && !has_cold &&
           (f_sw_hz == 0.0 || (igbt.zero() && diode.zero()));
  }
};

/// The loss of the whole bridge split by device and mechanism, W.
struct InverterLossBreakdown {
  double conduction_igbt_w = 0.0;
  double conduction_diode_w = 0.0;
  double switching_igbt_w = 0.0;
  double switching_diode_w = 0.0;
  bool refused = false;  ///< the modulation index exceeded 2 / sqrt 3: evaluated there instead
  [[nodiscard]] double total_w() const {
    return conduction_igbt_w + conduction_diode_w + switching_igbt_w + switching_diode_w;
  }
};

/// The largest modulation index SVPWM reaches in its linear range: 2 / sqrt 3.
inline constexpr double kSvpwmMaxModulation = 1.1547005383792515;

/// Q(phi) of the header comment: the zero sequence's share of the resistive conduction terms.
double svpwm_zero_sequence_q(double cos_phi);

/// The header comment's forms times six devices: peak phase current i_peak_a >= 0, modulation index m in
/// [0, 2 / sqrt 3] (beyond: refused), power factor cos_phi in [-1, 1], DC voltage vdc_v.
InverterLossBreakdown inverter_loss(const InverterLossParams& p, double i_peak_a, double m, double cos_phi,
                                    double vdc_v);

/// P_inv = k0 + k1 I + k2 I^2 + (k3 + k4 I) p_terminal in terms of the d-q current amplitude I and the terminal power
/// p (header comment: exact but for the zero-sequence term, which zero_sequence_bound_w bounds).
struct InverterLossCoefficients {
  double k0_w = 0.0;  ///< the switching energies' offsets: lost while the inverter modulates
  double k1_w_per_a = 0.0;
  double k2_w_per_a2 = 0.0;
  double k3 = 0.0;             ///< per W of terminal power
  double k4_per_a = 0.0;       ///< per A per W of terminal power
  double k_zs_w_per_a2 = 0.0;  ///< 6 |r_CE - r_F| (2 / sqrt 3) max|Q| / (8 pi): the term left out, per A^2
  [[nodiscard]] double loss_w(double i_amp_a, double p_terminal_w) const {
    return k0_w + k1_w_per_a * i_amp_a + k2_w_per_a2 * i_amp_a * i_amp_a + (k3 + k4_per_a * i_amp_a) * p_terminal_w;
  }
  [[nodiscard]] double zero_sequence_bound_w(double i_amp_a) const { return k_zs_w_per_a2 * i_amp_a * i_amp_a; }
};
InverterLossCoefficients inverter_loss_coefficients(const InverterLossParams& p, double vdc_v);

/// The loss at one instant from the d-q stator currents and terminal voltages (amplitude-invariant).
InverterLossBreakdown inverter_loss_dq(const InverterLossParams& p, double vdc_v, double i_d_a, double i_q_a,
                                       double u_d_v, double u_q_v);
inline double inverter_loss_dq_w(const InverterLossParams& p, double vdc_v, double i_d_a, double i_q_a, double u_d_v,
                                 double u_q_v) {
  return inverter_loss_dq(p, vdc_v, i_d_a, i_q_a, u_d_v, u_q_v).total_w();
}

}  // namespace ev4wd

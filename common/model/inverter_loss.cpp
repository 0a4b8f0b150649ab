#include "model/inverter_loss.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace ev4wd {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDevices = 6.0;  // three legs, two switch positions each
constexpr int kZeroSequenceTerms = 40;
constexpr double kMaxAbsQ = 0.1101;  // an upper bound of |Q(phi)| (0.110042 at cos(3 phi) = 1)

/// -4 b_n / (n (n^2 - 4)) for n = 3 (2 k + 1) (header comment).
const std::array<double, kZeroSequenceTerms>& zero_sequence_weights() {
  static const std::array<double, kZeroSequenceTerms> w = [] {
    std::array<double, kZeroSequenceTerms> out{};
    for (int k = 0; k < kZeroSequenceTerms; ++k) {
      const double n = 3.0 * (2.0 * k + 1.0);
      const double b =
          (6.0 / kPi) * (std::sin((n - 1.0) * kPi / 6.0) / (n - 1.0) - std::sin((n + 1.0) * kPi / 6.0) / (n + 1.0));
      out[static_cast<std::size_t>(k)] = -4.0 * b / (n * (n * n - 4.0));
    }
    return out;
  }();
  return w;
}

double voltage_scale(const InverterLossParams& p, double vdc_v) {
  const double ratio = std::max(vdc_v, 0.0) / p.ref_voltage_v;
  return p.voltage_exponent == 1.0 ? ratio : std::pow(ratio, p.voltage_exponent);
}

/// (1 / (2 pi)) int_0^pi E(I sin theta) d theta = a / 2 + b I / pi + c I^2 / 4 (header comment).
double mean_pulse_energy(const SwitchingEnergy& e, double i) {
  return e.a_j / 2.0 + e.b_j_per_a * i / kPi + e.c_j_per_a2 * i * i / 4.0;
}
}  // namespace

ForwardCharacteristics InverterLossParams::conduction() const {
  if (!has_cold) {
    return hot;
  }
  const double s = std::clamp((junction_temperature_c - kColdC) / (kHotC - kColdC), 0.0, 1.0);
  const auto lerp = [s](double c, double h) { return c + s * (h - c); };
  return {lerp(cold.v_ce0_v, hot.v_ce0_v), lerp(cold.r_ce_ohm, hot.r_ce_ohm), lerp(cold.v_f0_v, hot.v_f0_v),
          lerp(cold.r_f_ohm, hot.r_f_ohm)};
}

double svpwm_zero_sequence_q(double cos_phi) {
  // cos(n phi) for n = 3 (2 k + 1) as Chebyshev polynomials of cos(3 phi) = 4 cos^3 - 3 cos: T_{m+1} = 2 x T_m -
  // T_{m-1}.
  const double c = std::clamp(cos_phi, -1.0, 1.0);
  const double x = (4.0 * c * c - 3.0) * c;
  const auto& w = zero_sequence_weights();
  double t_prev = 1.0;  // T_0
  double t = x;         // T_1
  double q = 0.0;
  for (int k = 0; k < kZeroSequenceTerms; ++k) {
    q += w[static_cast<std::size_t>(k)] * t;  // T_{2k+1}
    for (int s = 0; s < 2; ++s) {             // to T_{2k+3}
      const double next = 2.0 * x * t - t_prev;
      t_prev = t;
      t = next;
    }
  }
  return q;
}

InverterLossBreakdown inverter_loss(const InverterLossParams& p, double i_peak_a, double m, double cos_phi,
                                    double vdc_v) {
  InverterLossBreakdown b;
  const double i = std::isfinite(i_peak_a) ? std::max(i_peak_a, 0.0) : 0.0;
  double mm = std::isfinite(m) ? std::max(m, 0.0) : 0.0;
  if (mm > kSvpwmMaxModulation * (1.0 + 1e-12) || !std::isfinite(m)) {
    b.refused = true;
    mm = std::min(mm, kSvpwmMaxModulation);
  }
  const double cp = std::isfinite(cos_phi) ? std::clamp(cos_phi, -1.0, 1.0) : 0.0;
  const double mc = mm * cp;
  const double zs = mm * svpwm_zero_sequence_q(cp) / (8.0 * kPi);
  const ForwardCharacteristics f = p.conduction();
  // AN2008-03's conduction losses with SVPWM's zero sequence (header comment). The integrands are >= 0 for
  // m <= 2 / sqrt 3; the max() only removes rounding at the corners where a device's duty touches 0 or 1.
  b.conduction_igbt_w = std::max(0.0, kDevices * (f.v_ce0_v * i * (1.0 / (2.0 * kPi) + mc / 8.0) +
                                                  f.r_ce_ohm * i * i * (1.0 / 8.0 + mc / (3.0 * kPi) + zs)));
  b.conduction_diode_w = std::max(0.0, kDevices * (f.v_f0_v * i * (1.0 / (2.0 * kPi) - mc / 8.0) +
                                                   f.r_f_ohm * i * i * (1.0 / 8.0 - mc / (3.0 * kPi) - zs)));
  // Switching: the energy per pulse at the present current, over the half period the device carries it.
  const double scale = p.f_sw_hz * voltage_scale(p, vdc_v);
  b.switching_igbt_w = std::max(0.0, kDevices * scale * mean_pulse_energy(p.igbt, i));
  b.switching_diode_w = std::max(0.0, kDevices * scale * mean_pulse_energy(p.diode, i));
  return b;
}

InverterLossCoefficients inverter_loss_coefficients(const InverterLossParams& p, double vdc_v) {
  // I M cos(phi) = 4 p / (3 V_dc) (header comment).
  InverterLossCoefficients c;
  const ForwardCharacteristics f = p.conduction();
  const double g = 4.0 / (3.0 * vdc_v);
  const double sw = p.f_sw_hz * voltage_scale(p, vdc_v);
  c.k0_w = kDevices * sw * (p.igbt.a_j + p.diode.a_j) / 2.0;
  c.k1_w_per_a = kDevices * ((f.v_ce0_v + f.v_f0_v) / (2.0 * kPi) + sw * (p.igbt.b_j_per_a + p.diode.b_j_per_a) / kPi);
  c.k2_w_per_a2 = kDevices * ((f.r_ce_ohm + f.r_f_ohm) / 8.0 + sw * (p.igbt.c_j_per_a2 + p.diode.c_j_per_a2) / 4.0);
  c.k3 = kDevices * (f.v_ce0_v - f.v_f0_v) / 8.0 * g;
  c.k4_per_a = kDevices * (f.r_ce_ohm - f.r_f_ohm) / (3.0 * kPi) * g;
  c.k_zs_w_per_a2 = kDevices * std::abs(f.r_ce_ohm - f.r_f_ohm) * kSvpwmMaxModulation * kMaxAbsQ / (8.0 * kPi);
  return c;
}

InverterLossBreakdown inverter_loss_dq(const InverterLossParams& p, double vdc_v, double i_d_a, double i_q_a,
                                       double u_d_v, double u_q_v) {
  const double i = std::hypot(i_d_a, i_q_a);
  const double u = std::hypot(u_d_v, u_q_v);
  const double m = u / (0.5 * vdc_v);
  const double cos_phi = (i > 0.0 && u > 0.0) ? (u_d_v * i_d_a + u_q_v * i_q_a) / (u * i) : 0.0;
  return inverter_loss(p, i, m, cos_phi, vdc_v);
}

}  // namespace ev4wd

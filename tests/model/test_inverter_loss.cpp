// Power-stage losses (model/inverter_loss.hpp): the closed forms against an independent numerical quadrature of the
// device equations under SVPWM (the zero sequence built from the three phase references, not from the series),
// non-negative everywhere and refused beyond the linear range; the switching-energy curve and its fit to the
// datasheet-class points; the temperature columns; the d-q coefficient form and the majoriser mpc-total prices it
// with; the circuit reporting the loss at its operating points.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "model/inverter_loss.hpp"
#include "model/pmsm.hpp"
#include "params/params_io.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

constexpr double kPi = std::numbers::pi;

InverterLossParams module() {
  return automotive_igbt_module_losses();
}

/// SVPWM's upper-switch duty of the phase whose reference is at angle x: the three sinusoidal references, the
/// min-max zero sequence -(max + min) / 2 added to each, d = (1 + v + v0) / 2.
double svpwm_duty(double m, double x) {
  const std::array<double, 3> v{m * std::sin(x), m * std::sin(x - 2.0 * kPi / 3.0), m * std::sin(x + 2.0 * kPi / 3.0)};
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  const double v0 = -0.5 * (*lo + *hi);
  return 0.5 * (1.0 + v[0] + v0);
}

/// One IGBT and one diode averaged over a fundamental period from the instantaneous device losses: phase current
/// i = I sin(theta), phase voltage angle theta + phi. While i > 0 (theta in [0, pi]) the upper IGBT carries i for the
/// fraction d of each PWM period and the lower diode for 1 - d, and each switches once per PWM period at the present
/// current (E(i) per pulse, scaled in V_dc); the other half period mirrors this for the other pair. Times six.
InverterLossBreakdown quadrature(const InverterLossParams& p, double i_peak, double m, double phi, double vdc) {
  constexpr int kN = 20000;
  const ForwardCharacteristics f = p.conduction();
  InverterLossBreakdown b;
  const double dt = kPi / kN;
  const double vs = std::pow(vdc / p.ref_voltage_v, p.voltage_exponent);
  for (int k = 0; k < kN; ++k) {
    const double th = (k + 0.5) * dt;
    const double i = i_peak * std::sin(th);
    const double d = svpwm_duty(m, th + phi);
    b.conduction_igbt_w += (f.v_ce0_v * i + f.r_ce_ohm * i * i) * d * dt;
    b.conduction_diode_w += (f.v_f0_v * i + f.r_f_ohm * i * i) * (1.0 - d) * dt;
    b.switching_igbt_w += p.f_sw_hz * vs * p.igbt.at(i) * dt;
    b.switching_diode_w += p.f_sw_hz * vs * p.diode.at(i) * dt;
  }
  const double scale = 6.0 / (2.0 * kPi);
  b.conduction_igbt_w *= scale;
  b.conduction_diode_w *= scale;
  b.switching_igbt_w *= scale;
  b.switching_diode_w *= scale;
  return b;
}

void expect_close(double model, double reference, double rel, const std::string& what) {
  EXPECT_NEAR(model, reference, rel * std::abs(reference) + 1e-9) << what;
}

TEST(InverterLoss, ClosedFormsAgreeWithTheQuadratureOfTheDeviceEquationsOverTheWholeRange) {
  // M in [0, 2 / sqrt 3], cos(phi) in [-1, 1] (phi in [0, pi]: the losses depend on cos(phi) only), I from 1 A to the
  // module's rating; every device within 0.5 % of the quadrature, and no loss below zero.
  const InverterLossParams p = module();
  const double rated = p.rated_current_a;
  int points = 0;
  for (const double m : {0.0, 0.2, 0.5, 0.8, 1.0, 1.08, 1.12, kSvpwmMaxModulation}) {
    for (int kp = 0; kp <= 12; ++kp) {
      const double phi = kPi * kp / 12.0;
      for (const double i : {1.0, 10.0, 40.0, 70.0, 150.0, rated}) {
        const InverterLossBreakdown c = inverter_loss(p, i, m, std::cos(phi), 300.0);
        const InverterLossBreakdown q = quadrature(p, i, m, phi, 300.0);
        const std::string at = "I " + std::to_string(i) + " M " + std::to_string(m) + " phi " + std::to_string(phi);
        EXPECT_FALSE(c.refused) << at;
        expect_close(c.conduction_igbt_w, q.conduction_igbt_w, 5e-3, "IGBT conduction at " + at);
        expect_close(c.conduction_diode_w, q.conduction_diode_w, 5e-3, "diode conduction at " + at);
        expect_close(c.switching_igbt_w, q.switching_igbt_w, 5e-3, "IGBT switching at " + at);
        expect_close(c.switching_diode_w, q.switching_diode_w, 5e-3, "diode switching at " + at);
        for (const double w : {c.conduction_igbt_w, c.conduction_diode_w, c.switching_igbt_w, c.switching_diode_w,
                               q.conduction_igbt_w, q.conduction_diode_w}) {
          EXPECT_GE(w, 0.0) << at;
        }
        ++points;
      }
    }
  }
  EXPECT_EQ(points, 8 * 13 * 6);
}

TEST(InverterLoss, OvermodulationSplitIsSvpwmsNotSinusoidalPwms) {
  // At M = 1.1 sinusoidal PWM's duty leaves [0, 1] for part of the period; SVPWM's does not. The split follows
  // SVPWM: the series term Q moves conduction between IGBT and diode by r I^2 M Q / (8 pi) per device.
  const InverterLossParams p = module();
  const double i = 300.0;
  const double m = 1.1;
  const InverterLossBreakdown c = inverter_loss(p, i, m, 1.0, 300.0);
  const InverterLossBreakdown q = quadrature(p, i, m, 0.0, 300.0);
  expect_close(c.conduction_diode_w, q.conduction_diode_w, 1e-6, "diode at M 1.1, cos 1");
  const ForwardCharacteristics f = p.conduction();
  const double spwm_diode =
      6.0 * (f.v_f0_v * i * (1.0 / (2.0 * kPi) - m / 8.0) + f.r_f_ohm * i * i * (1.0 / 8.0 - m / (3.0 * kPi)));
  EXPECT_GT(std::abs(spwm_diode - q.conduction_diode_w), 0.05 * q.conduction_diode_w);  // the old form's error
  EXPECT_NEAR(svpwm_zero_sequence_q(1.0), -0.110042339632, 1e-10);
  EXPECT_NEAR(svpwm_zero_sequence_q(-1.0), 0.110042339632, 1e-10);
  EXPECT_NEAR(svpwm_zero_sequence_q(std::cos(1.0)), 0.108956824812, 1e-10);
}

TEST(InverterLoss, NoDeviceLossIsNegativeAtTheCornersAndOvermodulationIsRefused) {
  const InverterLossParams p = module();
  for (const double i : {0.0, 1.0, p.rated_current_a}) {
    for (const double cp : {-1.0, 1.0}) {
      const InverterLossBreakdown c = inverter_loss(p, i, kSvpwmMaxModulation, cp, 300.0);
      EXPECT_FALSE(c.refused);
      for (const double w : {c.conduction_igbt_w, c.conduction_diode_w, c.switching_igbt_w, c.switching_diode_w}) {
        EXPECT_GE(w, 0.0) << "I " << i << " cos " << cp;
      }
    }
  }
  // SPWM's forms went negative here (I = 300 A, M = 1.25, cos 1: diode conduction -2.15 W). M beyond 2 / sqrt 3 is
  // refused: flagged and evaluated at the limit, never negative, never NaN.
  const InverterLossBreakdown over = inverter_loss(p, 300.0, 1.25, 1.0, 300.0);
  const InverterLossBreakdown at_limit = inverter_loss(p, 300.0, kSvpwmMaxModulation, 1.0, 300.0);
  EXPECT_TRUE(over.refused);
  EXPECT_EQ(over.total_w(), at_limit.total_w());
  EXPECT_GE(over.conduction_diode_w, 0.0);
  const InverterLossBreakdown nan = inverter_loss(p, std::nan(""), std::nan(""), std::nan(""), 300.0);
  EXPECT_TRUE(nan.refused);
  EXPECT_TRUE(std::isfinite(nan.total_w()));
  EXPECT_GE(nan.total_w(), 0.0);
}

TEST(InverterLoss, LinearSwitchingModelIsTheCurvesSpecialCase) {
  // a = c = 0, k_v = 1: AN2008-03's P_sw = 6 f_sw E_ref (I / pi) / I_ref (V_dc / V_ref).
  InverterLossParams p;
  p.igbt = {0.0, 16e-3 / 400.0, 0.0};
  p.diode = {0.0, 6.5e-3 / 400.0, 0.0};
  p.ref_voltage_v = 300.0;
  p.f_sw_hz = 10000.0;
  const InverterLossBreakdown b = inverter_loss(p, 40.0, 0.5, 0.9, 250.0);
  EXPECT_NEAR(b.switching_igbt_w, 6.0 * 1e4 * 16e-3 * (40.0 / kPi) / 400.0 * (250.0 / 300.0), 1e-12);
  EXPECT_NEAR(b.switching_diode_w, 6.0 * 1e4 * 6.5e-3 * (40.0 / kPi) / 400.0 * (250.0 / 300.0), 1e-12);
  // The offset is lost at every pulse: 3 f_sw a while the inverter modulates, also at zero current.
  p.igbt.a_j = 0.5e-3;
  EXPECT_NEAR(inverter_loss(p, 0.0, 0.0, 0.0, 300.0).switching_igbt_w, 3.0 * 1e4 * 0.5e-3, 1e-12);
  // The voltage exponent.
  p.voltage_exponent = 1.3;
  EXPECT_NEAR(inverter_loss(p, 40.0, 0.5, 1.0, 150.0).switching_igbt_w,
              std::pow(0.5, 1.3) * inverter_loss(p, 40.0, 0.5, 1.0, 300.0).switching_igbt_w, 1e-12);
}

TEST(InverterLoss, ConductionFollowsTheJunctionTemperatureBetweenTheColumns) {
  InverterLossParams p = module();
  ASSERT_TRUE(p.has_cold);
  p.junction_temperature_c = 25.0;
  EXPECT_EQ(p.conduction().v_ce0_v, p.cold.v_ce0_v);
  EXPECT_EQ(p.conduction().r_f_ohm, p.cold.r_f_ohm);
  p.junction_temperature_c = 87.5;
  EXPECT_NEAR(p.conduction().r_ce_ohm, 0.5 * (p.cold.r_ce_ohm + p.hot.r_ce_ohm), 1e-15);
  EXPECT_NEAR(p.conduction().v_f0_v, 0.5 * (p.cold.v_f0_v + p.hot.v_f0_v), 1e-15);
  // The IGBT's forward drop at its rating has the datasheet's positive temperature coefficient: at 400 A it loses
  // more hot than cold, and the conduction loss at the rating grows with temperature.
  const double cold = inverter_loss(p, 400.0, 1.0, 0.9, 300.0).conduction_igbt_w;
  p.junction_temperature_c = 150.0;
  EXPECT_GT(inverter_loss(p, 400.0, 1.0, 0.9, 300.0).conduction_igbt_w, cold);
}

std::vector<std::array<double, 4>> switching_points() {
  std::ifstream f(std::string(EV4WD_SOURCE_DIR) + "/deploy/params/igbt-650v-400a-switching.csv");
  std::vector<std::array<double, 4>> rows;
  std::string line;
  bool header = true;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    if (header) {
      header = false;
      continue;
    }
    std::array<double, 4> r{};
    std::stringstream ss(line);
    std::string cell;
    for (double& x : r) {
      std::getline(ss, cell, ',');
      x = std::stod(cell);
    }
    rows.push_back(r);
  }
  return rows;
}

TEST(InverterLoss, SwitchingCurvesHoldTheDatasheetClassPointsOverTheDrivesRange) {
  const std::vector<std::array<double, 4>> pts = switching_points();
  ASSERT_GE(pts.size(), 10U);
  const VehicleParams v = load_vehicle_params(std::string(EV4WD_SOURCE_DIR) + "/deploy/params/vehicle-a-inv.yaml");
  const InverterLossParams& p = v.drives[0].inverter.losses;
  const double i_max = v.drives[0].motor.i_max_a;
  int inside = 0;
  for (const auto& [i, e_on, e_off, e_rec] : pts) {
    if (i < 10.0 || i > i_max) {
      continue;
    }
    ++inside;
    // mJ against J: the IGBT's fit within 1 %, the diode's (held rising up to the rating) within 6 %.
    EXPECT_NEAR(p.igbt.at(i) * 1e3, e_on + e_off, 0.01 * (e_on + e_off)) << i << " A";
    EXPECT_NEAR(p.diode.at(i) * 1e3, e_rec, 0.06 * e_rec) << i << " A";
  }
  EXPECT_GE(inside, 6);
  // Rising and non-negative up to the rating, so no switching loss can be negative.
  for (double i = 0.0; i + 1.0 <= p.rated_current_a; i += 1.0) {
    EXPECT_GE(p.igbt.at(i + 1.0), p.igbt.at(i));
    EXPECT_GE(p.diode.at(i + 1.0) + 1e-15, p.diode.at(i));
    EXPECT_GE(p.diode.at(i), 0.0);
  }
}

TEST(InverterLoss, DqCoefficientFormEqualsTheClosedFormButForTheBoundedZeroSequence) {
  InverterLossParams p = module();
  for (int equal_slopes = 0; equal_slopes < 2; ++equal_slopes) {
    if (equal_slopes == 1) {
      p.hot.r_f_ohm = p.hot.r_ce_ohm;  // the zero sequence only moves loss between IGBT and diode: gone in total
      p.cold.r_f_ohm = p.cold.r_ce_ohm;
    }
    const InverterLossCoefficients k = inverter_loss_coefficients(p, 300.0);
    double worst = 0.0;
    for (const auto& [id, iq, ud, uq] :
         {std::array<double, 4>{-3.0, 40.0, -20.0, 120.0}, std::array<double, 4>{0.5, -25.0, 10.0, 90.0},
          std::array<double, 4>{-10.0, 60.0, -60.0, 150.0}, std::array<double, 4>{-20.0, 66.0, -90.0, 140.0},
          std::array<double, 4>{0.0, 70.0, 0.0, 173.0}}) {
      const double i = std::hypot(id, iq);
      const double pt = 1.5 * (ud * id + uq * iq);
      const double gap = std::abs(k.loss_w(i, pt) - inverter_loss_dq_w(p, 300.0, id, iq, ud, uq));
      EXPECT_LE(gap, k.zero_sequence_bound_w(i) + 1e-9) << id << " " << iq;
      worst = std::max(worst, gap);
    }
    if (equal_slopes == 1) {
      EXPECT_LT(worst, 1e-9);
    } else {
      EXPECT_GT(worst, 1e-4);  // the term is there, and the bound is not vacuous
      EXPECT_LT(k.zero_sequence_bound_w(70.0), 0.06);
    }
  }
}

TEST(InverterLoss, MpcTotalsMajoriserStillBoundsTheLossWithTheCurves) {
  // mpc-total prices k1 I by its quadratic majoriser at the previous plan's amplitude rho (alloc/mpc_total.hpp):
  // k1 (I^2 + rho^2) / (2 rho) >= k1 I for every I, equal at I = rho, as long as k1 >= 0. The curves' b and the
  // thresholds keep k1 > 0; a concave E_rec (c < 0) lowers k2 but the quadratic terms are priced exactly.
  const InverterLossCoefficients k = inverter_loss_coefficients(module(), 300.0);
  ASSERT_GT(k.k1_w_per_a, 0.0);
  for (const double rho : {0.5, 5.0, 20.0, 70.0}) {
    for (double i = 0.0; i <= 80.0; i += 0.5) {
      const double priced = k.k1_w_per_a * (i * i + rho * rho) / (2.0 * rho) + k.k2_w_per_a2 * i * i;
      EXPECT_GE(priced, k.k1_w_per_a * i + k.k2_w_per_a2 * i * i - 1e-12) << i << " " << rho;
    }
    EXPECT_NEAR(k.k1_w_per_a * (rho * rho + rho * rho) / (2.0 * rho), k.k1_w_per_a * rho, 1e-12);
  }
}

TEST(InverterLoss, ScaleAtPartLoadIsThatOfTheMotorsCopperLoss) {
  // The reason the model exists: vehicle-a-inv's inverter at 20 A loses as much as the motor's copper.
  const double p_inv = inverter_loss(module(), 20.0, 0.5, 0.9, 300.0).total_w();
  const double p_cu = 1.5 * 0.12 * 20.0 * 20.0;
  EXPECT_GT(p_inv, 0.5 * p_cu);
  EXPECT_LT(p_inv, 2.0 * p_cu);
}

TEST(InverterLoss, CircuitReportsTheLossAndIntegratesItOverAStep) {
  DriveParams d;
  d.inverter.losses = module();
  const PmsmCircuit c(d.motor, d.inverter);
  const double omega_m = 50.0;
  const PmsmOperatingPoint op = c.steady_state(0.0, 40.0, omega_m);
  EXPECT_NEAR(op.p_inverter_w, inverter_loss_dq_w(d.inverter.losses, 300.0, op.i_d_a, op.i_q_a, op.u_d_v, op.u_q_v),
              1e-12);
  EXPECT_GT(op.p_inverter_w, 50.0);
  // In steady state the step's inverter energy is the power times the step.
  const PmsmStepResult s = c.step(PmsmState{0.0, 40.0}, op.u_d_v, op.u_q_v, omega_m, 1e-3);
  EXPECT_NEAR(s.e_inverter_j, op.p_inverter_w * 1e-3, 1e-9);
  EXPECT_EQ(s.inverter_refused, 0);
  // Voltages beyond the circle V_dc / sqrt 3 (the wheel unit never applies them): refused and counted, finite.
  const PmsmStepResult over = c.step(PmsmState{0.0, 40.0}, 0.0, 1.2 * 300.0 / std::sqrt(3.0), omega_m, 1e-3);
  EXPECT_EQ(over.inverter_refused, 3);
  EXPECT_TRUE(std::isfinite(over.e_inverter_j));
  EXPECT_GT(over.e_inverter_j, 0.0);
  // Lossless inverter: exactly zero.
  const PmsmCircuit lossless(d.motor, InverterParams{});
  EXPECT_EQ(lossless.step(PmsmState{0.0, 40.0}, op.u_d_v, op.u_q_v, omega_m, 1e-3).e_inverter_j, 0.0);
}

}  // namespace
}  // namespace ev4wd

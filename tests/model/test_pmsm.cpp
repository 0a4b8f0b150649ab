// Physics of the PMSM circuit with iron losses (models.md; seed 000 eqs. 8-12, 18).
#include <gtest/gtest.h>

#include <cmath>

#include "model/expm.hpp"
#include "model/pmsm.hpp"
#include "model/pmsm_control_model.hpp"

namespace ev4wd {
namespace {

// Motor set A (reference parameters.md) with its 300 V bus.
MotorParams motor_a() {
  return MotorParams{};
}
InverterParams inverter_a() {
  return InverterParams{};
}

constexpr double kWheelRadius_m = 0.298;  // vehicle A
constexpr double kSpeed50kmh_m_s = 50.0 / 3.6;

TEST(PmsmCircuit, SteadyStateTorqueIsOnePointFivePnPsiIqt) {
  const PmsmCircuit m(motor_a(), inverter_a());
  const double omega_m = kSpeed50kmh_m_s / kWheelRadius_m;
  const double i_qt = 40.0;
  const PmsmOperatingPoint ss = m.steady_state(0.0, i_qt, omega_m);
  // Drive the circuit with the steady-state voltages for long enough: the currents settle to (0, i_qt).
  PmsmState x{};
  for (int k = 0; k < 400; ++k) {
    x = m.step(x, ss.u_d_v, ss.u_q_v, omega_m, 1e-3).end;
  }
  EXPECT_NEAR(x.i_qt_a, i_qt, 1e-9);
  EXPECT_NEAR(x.i_dt_a, 0.0, 1e-9);
  const double expected_nm = 1.5 * 8 * 0.12 * i_qt;
  EXPECT_NEAR(m.torque_nm(x), expected_nm, 1e-9 * expected_nm);
}

TEST(PmsmCircuit, PowerBalanceClosesPointwiseAndOverATransient) {
  const PmsmCircuit m(motor_a(), InverterParams{300.0, 0.12});  // with the series resistor too
  const double omega_m = 60.0;
  PmsmState x{3.0, -10.0};
  double e_in = 0.0;
  double e_out = 0.0;
  double worst_pointwise = 0.0;
  const double w0 = m.magnetic_energy_j(x);
  for (int k = 0; k < 200; ++k) {
    const double u_d = 20.0 * std::sin(0.05 * k);
    const double u_q = 60.0 + 40.0 * std::cos(0.03 * k);
    const PmsmOperatingPoint op = m.evaluate(x, u_d, u_q, omega_m);
    const double rhs = op.p_copper_w + op.p_series_w + op.p_iron_w + op.p_mech_w + op.p_magnetic_w;
    worst_pointwise = std::max(worst_pointwise, std::abs(op.p_in_w - rhs) / std::max(1.0, std::abs(op.p_in_w)));
    const PmsmStepResult r = m.step(x, u_d, u_q, omega_m, 1e-3);
    e_in += r.e_in_j;
    e_out += r.e_copper_j + r.e_series_j + r.e_iron_j + r.e_mech_j;
    x = r.end;
  }
  EXPECT_LT(worst_pointwise, 1e-12);
  const double stored = m.magnetic_energy_j(x) - w0;
  EXPECT_LT(std::abs(e_in - e_out - stored) / std::abs(e_in), 1e-6);
}

// d/dt x = F x + G u + h integrated by classical RK4 at a fine step.
PmsmState rk4_reference(const PmsmCircuit& m, PmsmState x, double u_d, double u_q, double omega_m, double t,
                        int steps) {
  Eigen::Matrix2d f;
  Eigen::Matrix2d g;
  Eigen::Vector2d h;
  m.linear_model(m.motor().pole_pairs * omega_m, f, g, h);
  const Eigen::Vector2d c = g * Eigen::Vector2d(u_d, u_q) + h;
  Eigen::Vector2d s(x.i_dt_a, x.i_qt_a);
  const double dt = t / steps;
  for (int i = 0; i < steps; ++i) {
    const Eigen::Vector2d k1 = f * s + c;
    const Eigen::Vector2d k2 = f * (s + 0.5 * dt * k1) + c;
    const Eigen::Vector2d k3 = f * (s + 0.5 * dt * k2) + c;
    const Eigen::Vector2d k4 = f * (s + dt * k3) + c;
    s += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return PmsmState{s(0), s(1)};
}

TEST(PmsmCircuit, ZeroOrderHoldMatchesFineRk4WithSaliency) {
  MotorParams p = motor_a();
  p.lq_h = 1.6e-3;  // Ld != Lq is supported by the plant circuit
  const PmsmCircuit m(p, inverter_a());
  for (double omega_m : {0.0, 20.0, 110.0}) {
    const PmsmState x0{-5.0, 12.0};
    const PmsmState zoh = m.step(x0, -30.0, 90.0, omega_m, 1e-3).end;
    const PmsmState ref = rk4_reference(m, x0, -30.0, 90.0, omega_m, 1e-3, 2000);
    EXPECT_NEAR(zoh.i_dt_a, ref.i_dt_a, 1e-9) << "omega_m " << omega_m;
    EXPECT_NEAR(zoh.i_qt_a, ref.i_qt_a, 1e-9) << "omega_m " << omega_m;
  }
}

TEST(PmsmCircuit, NoLoadIronLossAt50KmhIsAbout60W) {
  const PmsmCircuit m(motor_a(), inverter_a());
  const double omega_m = kSpeed50kmh_m_s / kWheelRadius_m;
  // Zero torque: i_qt = 0. Back-EMF w_e psi_f = 44.7 V across Rf = 49.8 Ohm (parameters.md).
  const PmsmOperatingPoint op = m.steady_state(0.0, 0.0, omega_m);
  EXPECT_NEAR(op.p_iron_w, 60.0, 1.5);
  EXPECT_NEAR(m.iron_resistance_ohm(8 * omega_m), 49.8, 0.3);
}

TEST(PmsmCircuit, IronResistanceIsFiniteAtStandstill) {
  const PmsmCircuit m(motor_a(), inverter_a());
  EXPECT_TRUE(std::isfinite(m.iron_resistance_ohm(0.0)));
  EXPECT_GT(m.iron_resistance_ohm(0.0), 10.0 * m.motor().rs_ohm);
  const PmsmStepResult r = m.step(PmsmState{}, 0.0, 5.0, 0.0, 1e-3);
  EXPECT_TRUE(std::isfinite(r.end.i_qt_a));
  EXPECT_GT(r.end.i_qt_a, 0.0);
}

TEST(PmsmCircuit, TorqueLimitsRespectCurrentVoltageAndPower) {
  const PmsmCircuit m(motor_a(), inverter_a());
  const TorqueLimits low = m.torque_limits(10.0);
  // Current-limited at low speed: stator current amplitude 70 A, torque close to 1.5*8*0.12*70 = 100.8 N m.
  EXPECT_NEAR(low.max_nm, 100.8, 1.0);
  EXPECT_LT(low.min_nm, -99.0);
  const PmsmOperatingPoint at_max = m.steady_state(0.0, low.max_nm / (1.5 * 8 * 0.12), 10.0);
  EXPECT_NEAR(std::hypot(at_max.i_d_a, at_max.i_q_a), 70.0, 1e-6);
  // Back-EMF beyond the bus: nothing is reachable.
  const TorqueLimits none = m.torque_limits(200.0);  // w_e psi_f = 192 V > 173 V
  EXPECT_EQ(none.max_nm, 0.0);
  MotorParams p = motor_a();
  p.power_max_w = 2000.0;
  const TorqueLimits pow = PmsmCircuit(p, inverter_a()).torque_limits(50.0);
  EXPECT_NEAR(pow.max_nm, 40.0, 1e-9);
}

TEST(PmsmControlModel, MatchesCircuitInSteadyStateWithinItsApproximation) {
  const PmsmControlModel cm(motor_a(), inverter_a());
  const PmsmCircuit m(motor_a(), inverter_a());
  const double omega_m = 40.0;
  const PmsmOperatingPoint ss = m.steady_state(0.0, 30.0, omega_m);
  const PmsmDiscreteModel d = cm.discretise(8 * omega_m, 1e-3);
  Eigen::Vector2d x(ss.i_d_a, ss.i_q_a);
  for (int k = 0; k < 300; ++k) {
    x = d.a * x + d.b * Eigen::Vector2d(ss.u_d_v, ss.u_q_v) + d.c;
  }
  // The simplified model neglects w_e^2 Ls^2 / Rf^2 and Rs / Rf: a few percent, not more.
  EXPECT_NEAR(x(1), ss.i_q_a, 0.03 * ss.i_q_a);
  const double t_model = d.torque_row * x + d.torque_offset_nm;
  EXPECT_NEAR(t_model, ss.torque_nm, 0.03 * ss.torque_nm);
  EXPECT_NEAR(t_model, cm.torque_nm(x(0), x(1), 8 * omega_m), 1e-9);
}

TEST(Expm, ClosedFormZohMatchesTheAugmentedExponential) {
  for (double w : {0.0, 50.0, 900.0}) {
    Eigen::Matrix2d f;
    f << -120.0, w, -w, -120.0;
    Eigen::Matrix2d a;
    Eigen::Matrix2d psi;
    zoh_2x2(f, 1e-3, a, psi);
    Eigen::Matrix2d a_ref;
    Eigen::Matrix2d psi_ref;
    zoh_discretise<2, 2>(f, Eigen::Matrix2d::Identity(), 1e-3, a_ref, psi_ref);
    EXPECT_LT((a - a_ref).norm(), 1e-13) << w;
    EXPECT_LT((psi - psi_ref).norm(), 1e-16) << w;
  }
}

TEST(Expm, MatchesClosedFormRotation) {
  Eigen::Matrix2d m;
  m << -1.0, 7.0, -7.0, -1.0;
  const Eigen::Matrix2d e = expm<2>(m);
  EXPECT_NEAR(e(0, 0), std::exp(-1.0) * std::cos(7.0), 1e-13);
  EXPECT_NEAR(e(0, 1), std::exp(-1.0) * std::sin(7.0), 1e-13);
}

}  // namespace
}  // namespace ev4wd

// The inverter's own protection: whatever well-formed command it is given, the wheel unit keeps the stator
// current within i_max, the torque within the drive's limits and the voltage in the circle; the plant's check of
// a received torque against the same drive model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "control/drive_limits.hpp"
#include "control/wheel_unit.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

constexpr double kTs = 1e-3;
/// The limiter meets its constraints up to the rounding of the one-step prediction; this is the margin allowed.
constexpr double kCurrentTolerance = 1e-6;        // relative to i_max
constexpr double kTorqueTolerance = 1e-6;         // relative to the larger limit magnitude
constexpr double kEnergyBalanceTolerance = 1e-9;  // per step, relative to the step's energy turnover
constexpr int kFineSteps = 128;                   // sub-steps of the fine integration of one step's energies

struct DriveCase {
  std::string name;
  DriveParams drive;
  double omega_max_rad_s;  ///< below the speed where back-EMF reaches the voltage circle
};

std::vector<DriveCase> drive_cases() {
  const VehicleParams a = vehicle_a();
  const VehicleParams b = vehicle_b();
  DriveParams salient = a.drives[0];
  salient.motor.ld_h = 0.8e-3;  // Ld != Lq: reluctance torque, the general (non-closed-form) ZOH
  salient.motor.lq_h = 1.3e-3;
  return {{"vehicle-a front", a.drives[0], 150.0},
          {"vehicle-a rear (series resistor)", a.drives[2], 150.0},
          {"vehicle-b (power limit)", b.drives[0], 130.0},
          {"salient", salient, 150.0}};
}

TEST(WheelUnitLimits, RandomVoltageCommandsStayWithinTheCurrentAndTorqueLimits) {
  std::mt19937_64 rng(20240601);
  for (const DriveCase& dc : drive_cases()) {
    const WheelUnit unit(dc.drive, WheelUnitParams{});
    const double i_max = dc.drive.motor.i_max_a;
    const double u_max = dc.drive.inverter.u_max_v();
    std::uniform_real_distribution<double> speed(-20.0, dc.omega_max_rad_s);
    std::uniform_real_distribution<double> volt(-1.5 * u_max, 1.5 * u_max);  // within the range and beyond it
    WheelUnitState st;
    int limited = 0;
    int unchanged = 0;
    double worst_current_a = 0.0;
    double worst_balance = 0.0;
    for (int block = 0; block < 20; ++block) {
      const double omega = speed(rng);
      for (int k = 0; k < 150; ++k) {
        const WheelCommandIn cmd{WheelMode::kVoltage, 0.0, volt(rng), volt(rng)};
        const std::uint64_t before = st.limited_commands;
        const PmsmState x_before = st.motor;
        const WheelStepOutput o = unit.step(st, cmd, omega, kTs);
        const std::string where = dc.name + ", omega " + std::to_string(omega) + ", step " + std::to_string(k);
        ASSERT_TRUE(std::isfinite(o.motor.torque_mean_nm) && std::isfinite(st.i_d_meas_a) &&
                    std::isfinite(st.i_q_meas_a))
            << where;
        const double i_mag = std::hypot(st.i_d_meas_a, st.i_q_meas_a);
        worst_current_a = std::max(worst_current_a, i_mag);
        EXPECT_LE(i_mag, i_max * (1.0 + kCurrentTolerance)) << where;
        EXPECT_LE(std::hypot(o.applied.u_d_v, o.applied.u_q_v), u_max * (1.0 + 1e-12)) << where;
        const double t_tol = kTorqueTolerance * std::max({std::abs(o.limits.max_nm), std::abs(o.limits.min_nm), 1.0});
        EXPECT_LE(o.motor.torque_mean_nm, o.limits.max_nm + t_tol) << where;
        EXPECT_GE(o.motor.torque_mean_nm, o.limits.min_nm - t_tol) << where;
        EXPECT_LE(o.motor.at_end.torque_nm, o.limits.max_nm + t_tol) << where;
        EXPECT_GE(o.motor.at_end.torque_nm, o.limits.min_nm - t_tol) << where;
        // Limited exactly when flagged, and then counted once.
        const bool changed = o.applied.u_d_v != cmd.u_d_v || o.applied.u_q_v != cmd.u_q_v;
        const std::uint32_t bits =
            wheel_health::kVoltageLimited | wheel_health::kCurrentLimited | wheel_health::kTorqueLimited;
        EXPECT_EQ(changed, (o.health & bits) != 0) << where;
        EXPECT_EQ(st.limited_commands - before, changed ? 1U : 0U) << where;
        limited += changed ? 1 : 0;
        unchanged += changed ? 0 : 1;
        // The ledger books what was applied: the step is the circuit's own step with the applied voltages ...
        const PmsmStepResult& m = o.motor;
        const PmsmStepResult again = unit.circuit().step(x_before, o.applied.u_d_v, o.applied.u_q_v, omega, kTs);
        EXPECT_EQ(m.e_in_j, again.e_in_j) << where;
        EXPECT_EQ(m.end.i_qt_a, again.end.i_qt_a) << where;
        // ... and its energy balance closes: e_in = copper + series + iron + mech + magnetic change. Integrated
        // finely (the ledger's own Simpson's rule over one step leaves its quadrature error, up to 1e-2 of the
        // step's turnover after a voltage jump at speed, with or without limiting).
        double e_in = 0.0;
        double e_out = 0.0;
        double turnover = 0.0;
        PmsmState y = x_before;
        for (int j = 0; j < kFineSteps; ++j) {
          const PmsmStepResult f = unit.circuit().step(y, o.applied.u_d_v, o.applied.u_q_v, omega, kTs / kFineSteps);
          e_in += f.e_in_j;
          e_out += f.e_copper_j + f.e_series_j + f.e_iron_j + f.e_mech_j + f.e_magnetic_change_j;
          turnover += std::abs(f.e_in_j) + f.e_copper_j + f.e_series_j + f.e_iron_j + std::abs(f.e_mech_j) +
                      std::abs(f.e_magnetic_change_j);
          y = f.end;
        }
        const double balance = std::abs(e_in - e_out) / std::max(turnover, 1e-12);
        worst_balance = std::max(worst_balance, balance);
        EXPECT_LT(balance, kEnergyBalanceTolerance) << where;
        // Pointwise power balance at the end of the step (as test_pmsm.cpp, with 240 A drives among them).
        const PmsmOperatingPoint& e = m.at_end;
        const double rhs = e.p_copper_w + e.p_series_w + e.p_iron_w + e.p_mech_w + e.p_magnetic_w;
        EXPECT_LT(std::abs(e.p_in_w - rhs) / std::max(1.0, std::abs(e.p_in_w)), 1e-11) << where;
      }
    }
    EXPECT_GT(limited, 1000) << dc.name;  // most random commands are beyond some limit
    EXPECT_GT(unchanged, 10) << dc.name;
    EXPECT_GT(worst_current_a, 0.9 * i_max) << dc.name;  // and the limit is used, not avoided
    RecordProperty(dc.name + " worst current A", std::to_string(worst_current_a));
    RecordProperty(dc.name + " worst energy balance", std::to_string(worst_balance));
  }
}

TEST(WheelUnitLimits, AdmissibleVoltageCommandIsAppliedUnchanged) {
  const VehicleParams v = vehicle_a();
  const WheelUnit unit(v.drives[0], WheelUnitParams{});
  const double omega = 40.0;
  const PmsmOperatingPoint ss = unit.circuit().steady_state(0.0, 30.0, omega);  // well inside every limit
  WheelUnitState st;
  st.motor = PmsmState{0.0, 30.0};
  for (int k = 0; k < 50; ++k) {
    const WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kVoltage, 0.0, ss.u_d_v, ss.u_q_v}, omega, kTs);
    EXPECT_EQ(o.applied.u_d_v, ss.u_d_v);
    EXPECT_EQ(o.applied.u_q_v, ss.u_q_v);
    EXPECT_EQ(o.health, 0U);
  }
  EXPECT_EQ(st.limited_commands, 0U);
}

TEST(WheelUnitLimits, FullVoltageFromRestIsCutAtTheCurrentLimit) {
  const VehicleParams v = vehicle_a();
  const WheelUnit unit(v.drives[0], WheelUnitParams{});
  WheelUnitState st;
  for (int k = 0; k < 20; ++k) {  // without the limit: several hundred amperes after a few steps
    const WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kVoltage, 0.0, 0.0, 170.0}, 5.0, kTs);
    EXPECT_TRUE(o.health & wheel_health::kCurrentLimited) << k;
    EXPECT_LE(std::hypot(st.i_d_meas_a, st.i_q_meas_a), 70.0 * (1.0 + kCurrentTolerance)) << k;
  }
  EXPECT_EQ(st.limited_commands, 20U);
  EXPECT_GT(std::hypot(st.i_d_meas_a, st.i_q_meas_a), 60.0);  // pushed to the limit, not switched off
}

TEST(WheelUnitLimits, TorqueCommandBeyondTheLimitIsClampedFlaggedAndCounted) {
  const VehicleParams v = vehicle_a();
  const WheelUnit unit(v.drives[0], WheelUnitParams{});
  const double omega = 60.0;
  const TorqueLimits lim = unit.circuit().torque_limits(omega);
  for (double cmd : {500.0, -500.0}) {
    WheelUnitState st;
    WheelStepOutput o;
    for (int k = 0; k < 300; ++k) {
      o = unit.step(st, WheelCommandIn{WheelMode::kTorque, cmd, 0.0, 0.0}, omega, kTs);
      EXPECT_TRUE(o.health & wheel_health::kTorqueLimited);
      EXPECT_LE(o.motor.torque_mean_nm, lim.max_nm * 1.02);
      EXPECT_GE(o.motor.torque_mean_nm, lim.min_nm * 1.02);
    }
    EXPECT_NEAR(o.motor.torque_mean_nm, cmd > 0.0 ? lim.max_nm : lim.min_nm, 0.05);
    EXPECT_EQ(st.limited_commands, 300U);
  }
  // Within the limits: not flagged, not counted.
  WheelUnitState st;
  const WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kTorque, 50.0, 0.0, 0.0}, omega, kTs);
  EXPECT_FALSE(o.health & wheel_health::kTorqueLimited);
  EXPECT_EQ(st.limited_commands, 0U);
}

TEST(PlantTorqueCheck, TorqueBeyondTheDrivesLimitIsClampedToIt) {
  const VehicleParams v = vehicle_a();
  const PmsmCircuit c(v.drives[0].motor, v.drives[0].inverter);
  const TorqueLimits lim = c.torque_limits(50.0);
  const TorqueCheck hi = check_wheel_torque(lim, 500.0);
  EXPECT_TRUE(hi.clamped);
  EXPECT_EQ(hi.torque_nm, lim.max_nm);
  const TorqueCheck lo = check_wheel_torque(lim, -500.0);
  EXPECT_TRUE(lo.clamped);
  EXPECT_EQ(lo.torque_nm, lim.min_nm);
  const TorqueCheck nan = check_wheel_torque(lim, std::nan(""));
  EXPECT_TRUE(nan.clamped);
  EXPECT_EQ(nan.torque_nm, 0.0);
}

TEST(PlantTorqueCheck, TorqueWithinTheToleranceIsAppliedAsReceived) {
  const TorqueLimits lim{100.0, -90.0};
  const TorqueCheckTolerance tol{0.03, 0.5};
  for (double t : {0.0, 99.0, 100.0, 103.4, -90.0, -93.1}) {
    const TorqueCheck r = check_wheel_torque(lim, t, tol);
    EXPECT_FALSE(r.clamped) << t;
    EXPECT_EQ(r.torque_nm, t) << t;
  }
  EXPECT_TRUE(check_wheel_torque(lim, 103.6, tol).clamped);  // 100 + 3 % + 0.5 N m = 103.5
  EXPECT_TRUE(check_wheel_torque(lim, -93.3, tol).clamped);  // -90 - 2.7 - 0.5 = -93.2
  // Back-EMF above the bus: no torque available, only the absolute tolerance is left.
  EXPECT_TRUE(check_wheel_torque(TorqueLimits{}, 1.0, tol).clamped);
  EXPECT_EQ(check_wheel_torque(TorqueLimits{}, 1.0, tol).torque_nm, 0.0);
}

}  // namespace
}  // namespace ev4wd

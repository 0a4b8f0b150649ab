// The FOC current loop realising torque commands on the exact iron-loss circuit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control/foc.hpp"
#include "control/wheel_unit.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

struct StepResponse {
  double final_torque_nm = 0.0;
  double peak_torque_nm = 0.0;
  double peak_current_a = 0.0;
};

StepResponse torque_step(const DriveParams& drive, const FocParams& foc, double torque_nm, double omega_m) {
  const WheelUnit unit(drive, WheelUnitParams{foc, 2000.0});
  WheelUnitState st;
  StepResponse r;
  for (int k = 0; k < 300; ++k) {
    const WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kTorque, torque_nm, 0.0, 0.0}, omega_m, 1e-3);
    r.peak_torque_nm = std::max(r.peak_torque_nm, o.motor.torque_mean_nm);
    r.peak_current_a = std::max(r.peak_current_a, std::hypot(st.i_d_meas_a, st.i_q_meas_a));
    r.final_torque_nm = o.motor.torque_mean_nm;
  }
  return r;
}

TEST(Foc, TorqueStepSettlesWithoutOvershootBeyondTheCurrentLimit) {
  const VehicleParams v = vehicle_a();
  for (std::size_t w : {0U, 2U}) {  // front, and rear with its series resistor
    for (double omega : {0.0, 30.0, 90.0}) {
      const StepResponse r = torque_step(v.drives[w], FocParams{}, 95.0, omega);
      EXPECT_NEAR(r.final_torque_nm, 95.0, 0.05) << "wheel " << w << " omega " << omega;
      EXPECT_LT(r.peak_torque_nm, 95.0 * 1.02) << "wheel " << w << " omega " << omega;
      EXPECT_LT(r.peak_current_a, v.drives[w].motor.i_max_a) << "wheel " << w << " omega " << omega;
    }
  }
}

TEST(Foc, CommandBeyondTheLimitIsClampedToTheDrivesLimit) {
  const VehicleParams v = vehicle_a();
  const StepResponse r = torque_step(v.drives[0], FocParams{}, 500.0, 20.0);
  const double limit = PmsmCircuit(v.drives[0].motor, v.drives[0].inverter).torque_limits(20.0).max_nm;
  EXPECT_NEAR(r.final_torque_nm, limit, 0.05);
  EXPECT_LT(r.peak_current_a, 70.0 * 1.005);
}

TEST(Foc, LossMinimisingDAxisCurrentLowersTheInputPowerAtLightLoad) {
  const VehicleParams v = vehicle_a();
  const double omega = 100.0;  // about 107 km/h: iron loss dominates at light load
  const FocController zero(v.drives[0], FocParams{1e-3, 0.5, 0.05, 0.03, DAxisPolicy::kZero});
  const FocController lmin(v.drives[0], FocParams{1e-3, 0.5, 0.05, 0.03, DAxisPolicy::kLossMinimising});
  const CurrentReference rz = zero.reference(10.0, omega);
  const CurrentReference rl = lmin.reference(10.0, omega);
  EXPECT_LT(rl.i_dt_a, 0.0);
  const PmsmCircuit& c = zero.circuit();
  const double pz = c.steady_state(rz.i_dt_a, rz.i_qt_a, omega).p_in_w;
  const double pl = c.steady_state(rl.i_dt_a, rl.i_qt_a, omega).p_in_w;
  EXPECT_LT(pl, pz);
  // It is the minimum: nudging i_dt either way costs power.
  for (double d : {-0.5, 0.5}) {
    EXPECT_GT(c.steady_state(rl.i_dt_a + d, rl.i_qt_a, omega).p_in_w, pl);
  }
}

TEST(WheelUnit, NonFiniteCommandIsRejectedAndTheWheelRampsToZero) {
  const VehicleParams v = vehicle_a();
  const WheelUnit unit(v.drives[0], WheelUnitParams{});
  WheelUnitState st;
  for (int k = 0; k < 100; ++k) {
    (void)unit.step(st, WheelCommandIn{WheelMode::kTorque, 60.0, 0.0, 0.0}, 30.0, 1e-3);
  }
  EXPECT_NEAR(st.torque_mean_nm, 60.0, 0.5);
  WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kTorque, std::nan(""), 0.0, 0.0}, 30.0, 1e-3);
  EXPECT_TRUE(o.health & wheel_health::kCommandRejected);
  EXPECT_TRUE(o.health & wheel_health::kSafeState);
  EXPECT_EQ(st.rejected_commands, 1U);
  for (int k = 0; k < 100; ++k) {
    o = unit.step(st, WheelCommandIn{WheelMode::kSafe, 0.0, 0.0, 0.0}, 30.0, 1e-3);
    ASSERT_TRUE(std::isfinite(o.motor.torque_mean_nm));
  }
  EXPECT_NEAR(st.torque_mean_nm, 0.0, 0.5);
}

TEST(WheelUnit, TheSafeRampEndsWithinItsTimeFromAnyTorque) {
  // From the drive's peak torque, from a cruise torque and from regeneration, the ramp's reference comes down
  // linearly and is zero after safe_ramp_time_s (3 steps of 1 ms). The torque follows through the current loop,
  // which removes approach_fraction of the remaining error a period (its pole 1 - approach_fraction): from any
  // start it is below 0.5 N m within the ramp plus the loop's settling from the start torque, and stays there.
  const VehicleParams v = vehicle_a();
  const WheelUnitParams params{};
  const WheelUnit unit(v.drives[0], params);
  const double omega = 30.0;
  const TorqueLimits lim = unit.circuit().torque_limits(omega);
  const double ts = 1e-3;
  const double ramp_steps = params.safe_ramp_time_s / ts;
  const double pole = 1.0 - params.foc.approach_fraction;
  for (const double t0 : {0.98 * lim.max_nm, 15.0, 0.98 * lim.min_nm}) {
    WheelUnitState st;
    for (int k = 0; k < 200; ++k) {
      (void)unit.step(st, WheelCommandIn{WheelMode::kTorque, t0, 0.0, 0.0}, omega, ts);
    }
    ASSERT_NEAR(st.torque_mean_nm, t0, 0.01 * std::abs(t0) + 0.5);
    const double start = st.torque_mean_nm;
    const int settle = static_cast<int>(std::ceil(std::log(0.5 / std::abs(start)) / std::log(pole)));
    const int bound = static_cast<int>(std::ceil(ramp_steps - 1e-9)) + settle;
    int below_at = -1;
    for (int k = 0; k < bound + 20; ++k) {
      const WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kSafe, 0.0, 0.0, 0.0}, omega, ts);
      EXPECT_TRUE(o.health & wheel_health::kSafeState);
      EXPECT_NEAR(st.safe_torque_nm, start * std::max(0.0, 1.0 - (k + 1) / ramp_steps), 1e-9 * std::abs(start))
          << "step " << k << " of the ramp from " << start << " N m";
      if (below_at < 0 && std::abs(st.torque_mean_nm) < 0.5) {
        below_at = k + 1;
      }
      if (below_at >= 0) {
        EXPECT_LT(std::abs(st.torque_mean_nm), 0.5) << "step " << k << ": it stays at zero";
      }
    }
    EXPECT_GE(below_at, 1);
    EXPECT_LE(below_at, bound) << "from " << start << " N m: below 0.5 N m after " << below_at << " steps";
  }
  // A small torque ramps at the least slope (safe_ramp_rate_nm_s), not faster.
  WheelUnitState st;
  for (int k = 0; k < 200; ++k) {
    (void)unit.step(st, WheelCommandIn{WheelMode::kTorque, 4.0, 0.0, 0.0}, omega, ts);
  }
  const double small = st.torque_mean_nm;
  (void)unit.step(st, WheelCommandIn{WheelMode::kSafe, 0.0, 0.0, 0.0}, omega, ts);
  EXPECT_NEAR(st.safe_torque_nm, small - params.safe_ramp_rate_nm_s * ts, 1e-9);
}

TEST(WheelUnit, VoltageModeKeepsTheVoltageInTheCircle) {
  const VehicleParams v = vehicle_a();
  const WheelUnit unit(v.drives[0], WheelUnitParams{});
  WheelUnitState st;
  const WheelStepOutput o = unit.step(st, WheelCommandIn{WheelMode::kVoltage, 0.0, 300.0, 300.0}, 10.0, 1e-3);
  EXPECT_TRUE(o.health & wheel_health::kVoltageLimited);
  // Cut at the circle, then further so that the current stays within i_max (test_drive_limits.cpp).
  EXPECT_LE(std::hypot(o.applied.u_d_v, o.applied.u_q_v), 300.0 / std::sqrt(3.0) * (1.0 + 1e-12));
  EXPECT_TRUE(o.health & wheel_health::kCurrentLimited);
}

}  // namespace
}  // namespace ev4wd

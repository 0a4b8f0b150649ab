// The inverter backends (control/inverter.hpp): the simulated drive is the wheel unit itself, and the fault
// injector makes any backend behave as a drive with a self-reported fault (torque lost, stuck, derated), checked
// with a test double that records what it was told and on the simulated PMSM drive.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "control/inverter.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

constexpr double kTs = 1e-3;
constexpr double kOmega = 40.0;                 // rad/s, well below the field-weakening speed
constexpr TorqueLimits kLimits{120.0, -100.0};  // the double's limits, N m
constexpr double kPresentTorqueNm = 30.0;       // the double's mean torque of the last step
constexpr std::uint32_t kOwnHealth = wheel_health::kTorqueLimited;

/// A backend that records the command it was given and reports fixed limits, torque and health.
class RecordingBackend final : public InverterBackend {
 public:
  WheelStepOutput step(const WheelCommandIn& cmd, double /*omega*/, double /*ts*/) override {
    last = cmd;
    ++steps;
    WheelStepOutput o;
    o.limits = kLimits;
    o.health = kOwnHealth;
    return o;
  }
  [[nodiscard]] const WheelUnitState& state() const override { return state_; }
  [[nodiscard]] TorqueLimits torque_limits(double /*omega*/) const override { return kLimits; }
  void reset(const WheelUnitState& s) override { state_ = s; }
  void set_torque(double t) { state_.torque_mean_nm = t; }

  WheelCommandIn last{};
  int steps = 0;

 private:
  WheelUnitState state_{};
};

struct Faulty {
  Faulty() {
    auto b = std::make_unique<RecordingBackend>();
    backend = b.get();
    backend->set_torque(kPresentTorqueNm);
    injector = std::make_unique<FaultInjector>(std::move(b));
  }
  RecordingBackend* backend = nullptr;
  std::unique_ptr<FaultInjector> injector;
};

WheelFault fault(WheelFaultKind kind, double fraction = 1.0) {
  WheelFault f;
  f.kind = kind;
  f.fraction = fraction;
  return f;
}

void expect_command(const WheelCommandIn& got, WheelMode mode, double torque_nm) {
  EXPECT_EQ(got.mode, mode);
  EXPECT_EQ(got.torque_nm, torque_nm);
}

TEST(FaultInjector, WithoutAFaultEveryCommandPassesUnchanged) {
  Faulty f;
  const WheelCommandIn v{WheelMode::kVoltage, 0.0, 12.0, -40.0};
  const WheelStepOutput o = f.injector->step(v, kOmega, kTs);
  EXPECT_EQ(f.backend->last.mode, WheelMode::kVoltage);
  EXPECT_EQ(f.backend->last.u_d_v, 12.0);
  EXPECT_EQ(f.backend->last.u_q_v, -40.0);
  EXPECT_EQ(o.health, kOwnHealth);
}

TEST(FaultInjector, TorqueLostCommandsZeroTorqueWhateverIsAskedAndSaysSo) {
  Faulty f;
  EXPECT_TRUE(f.injector->inject(fault(WheelFaultKind::kTorqueLost)));
  for (const WheelCommandIn c :
       {WheelCommandIn{WheelMode::kTorque, 80.0, 0.0, 0.0}, WheelCommandIn{WheelMode::kVoltage, 0.0, 10.0, 50.0},
        WheelCommandIn{WheelMode::kSafe, 0.0, 0.0, 0.0}}) {
    const WheelStepOutput o = f.injector->step(c, kOmega, kTs);
    expect_command(f.backend->last, WheelMode::kTorque, 0.0);
    EXPECT_EQ(o.health, kOwnHealth | wheel_health::kTorqueLost);
  }
}

TEST(FaultInjector, TorqueStuckHoldsTheTorqueOfTheStepBeforeTheFault) {
  Faulty f;
  EXPECT_TRUE(f.injector->inject(fault(WheelFaultKind::kTorqueStuck)));
  EXPECT_EQ(f.injector->stuck_torque_nm(), kPresentTorqueNm);
  f.backend->set_torque(-5.0);  // whatever the drive does later, the held value stays
  const WheelStepOutput o = f.injector->step(WheelCommandIn{WheelMode::kTorque, -90.0, 0.0, 0.0}, kOmega, kTs);
  expect_command(f.backend->last, WheelMode::kTorque, kPresentTorqueNm);
  EXPECT_EQ(o.health, kOwnHealth | wheel_health::kTorqueStuck);
  EXPECT_FALSE(f.injector->inject(fault(WheelFaultKind::kTorqueStuck)));  // the same fault: nothing new
  EXPECT_EQ(f.injector->stuck_torque_nm(), kPresentTorqueNm);
}

TEST(FaultInjector, DeratedClampsTorqueToTheFractionOfTheLimits) {
  constexpr double kFraction = 0.5;
  Faulty f;
  EXPECT_TRUE(f.injector->inject(fault(WheelFaultKind::kDerated, kFraction)));
  const WheelStepOutput o = f.injector->step(WheelCommandIn{WheelMode::kTorque, 100.0, 0.0, 0.0}, kOmega, kTs);
  expect_command(f.backend->last, WheelMode::kTorque, kFraction * kLimits.max_nm);
  EXPECT_EQ(derate_fraction(o.health), kFraction);
  EXPECT_NE(o.health & wheel_health::kDerated, 0U);
  EXPECT_NE(o.health & kOwnHealth, 0U);
  f.injector->step(WheelCommandIn{WheelMode::kTorque, -100.0, 0.0, 0.0}, kOmega, kTs);
  expect_command(f.backend->last, WheelMode::kTorque, kFraction * kLimits.min_nm);
  f.injector->step(WheelCommandIn{WheelMode::kTorque, 20.0, 0.0, 0.0}, kOmega, kTs);
  expect_command(f.backend->last, WheelMode::kTorque, 20.0);  // within the cut limits: as asked
}

TEST(FaultInjector, DeratedTurnsAVoltageCommandIntoItsPresentTorqueAndLeavesSafeStateAlone) {
  constexpr double kFraction = 0.2;  // cut limits 24 / -20 N m: the present 30 N m is clamped
  Faulty f;
  f.injector->inject(fault(WheelFaultKind::kDerated, kFraction));
  f.injector->step(WheelCommandIn{WheelMode::kVoltage, 0.0, 10.0, 50.0}, kOmega, kTs);
  expect_command(f.backend->last, WheelMode::kTorque, kFraction * kLimits.max_nm);
  f.injector->step(WheelCommandIn{WheelMode::kSafe, 0.0, 0.0, 0.0}, kOmega, kTs);
  EXPECT_EQ(f.backend->last.mode, WheelMode::kSafe);
}

TEST(FaultInjector, ClearingTheFaultRestoresThePassThrough) {
  Faulty f;
  f.injector->inject(fault(WheelFaultKind::kTorqueLost));
  EXPECT_TRUE(f.injector->inject(WheelFault{}));
  const WheelStepOutput o = f.injector->step(WheelCommandIn{WheelMode::kTorque, 80.0, 0.0, 0.0}, kOmega, kTs);
  expect_command(f.backend->last, WheelMode::kTorque, 80.0);
  EXPECT_EQ(o.health, kOwnHealth);
}

TEST(SimulatedInverter, StepsExactlyAsTheWheelUnit) {
  const DriveParams drive = vehicle_a().drives[0];
  const WheelUnit unit(drive, WheelUnitParams{});
  WheelUnitState st{};
  SimulatedInverter sim(drive, WheelUnitParams{});
  for (int k = 0; k < 50; ++k) {
    const WheelCommandIn c{WheelMode::kTorque, 60.0 * std::sin(0.1 * k), 0.0, 0.0};
    const WheelStepOutput a = unit.step(st, c, kOmega, kTs);
    const WheelStepOutput b = sim.step(c, kOmega, kTs);
    EXPECT_EQ(a.motor.e_in_j, b.motor.e_in_j);
    EXPECT_EQ(a.health, b.health);
    EXPECT_EQ(st.torque_mean_nm, sim.state().torque_mean_nm);
    EXPECT_EQ(st.i_q_meas_a, sim.state().i_q_meas_a);
  }
  EXPECT_EQ(sim.torque_limits(kOmega).max_nm, unit.circuit().torque_limits(kOmega).max_nm);
}

TEST(SimulatedInverter, WithTorqueLostThePmsmTorqueDecaysToZero) {
  const DriveParams drive = vehicle_a().drives[0];
  FaultInjector inv(std::make_unique<SimulatedInverter>(drive, WheelUnitParams{}));
  for (int k = 0; k < 100; ++k) {
    inv.step(WheelCommandIn{WheelMode::kTorque, 80.0, 0.0, 0.0}, kOmega, kTs);
  }
  EXPECT_GT(inv.state().torque_mean_nm, 70.0);
  inv.inject(fault(WheelFaultKind::kTorqueLost));
  WheelStepOutput o;
  for (int k = 0; k < 100; ++k) {
    o = inv.step(WheelCommandIn{WheelMode::kTorque, 80.0, 0.0, 0.0}, kOmega, kTs);
  }
  EXPECT_LT(std::abs(inv.state().torque_mean_nm), 0.5);
  EXPECT_NE(o.health & wheel_health::kTorqueLost, 0U);
}

TEST(SimulatedInverter, WithTorqueStuckThePmsmHoldsItsTorqueWhateverIsAsked) {
  const DriveParams drive = vehicle_a().drives[0];
  FaultInjector inv(std::make_unique<SimulatedInverter>(drive, WheelUnitParams{}));
  for (int k = 0; k < 100; ++k) {
    inv.step(WheelCommandIn{WheelMode::kTorque, 50.0, 0.0, 0.0}, kOmega, kTs);
  }
  const double held = inv.state().torque_mean_nm;
  inv.inject(fault(WheelFaultKind::kTorqueStuck));
  for (int k = 0; k < 100; ++k) {
    inv.step(WheelCommandIn{WheelMode::kTorque, -80.0, 0.0, 0.0}, kOmega, kTs);
  }
  EXPECT_NEAR(inv.state().torque_mean_nm, held, 0.5);
}

TEST(SimulatedInverter, DeratedThePmsmTorqueStaysWithinTheCutLimits) {
  constexpr double kFraction = 0.3;
  const DriveParams drive = vehicle_a().drives[0];
  FaultInjector inv(std::make_unique<SimulatedInverter>(drive, WheelUnitParams{}));
  inv.inject(fault(WheelFaultKind::kDerated, kFraction));
  const double cut_nm = kFraction * inv.torque_limits(kOmega).max_nm;
  for (int k = 0; k < 200; ++k) {
    inv.step(WheelCommandIn{WheelMode::kTorque, 1000.0, 0.0, 0.0}, kOmega, kTs);
  }
  EXPECT_LE(inv.state().torque_mean_nm, cut_nm * (1.0 + 1e-6));
  EXPECT_GT(inv.state().torque_mean_nm, 0.9 * cut_nm);
}

}  // namespace
}  // namespace ev4wd

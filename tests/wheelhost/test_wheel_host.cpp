// One wheel process hosting one or several wheels (WheelHost): the --wheel list, the names it gives, each hosted
// wheel starting as ev4wd-sim's and stepping as it would alone, faults striking only the wheel they are set for.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "model/vehicle.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/stages.hpp"
#include "wheelhost/wheel_host.hpp"

namespace ev4wd {
namespace {

constexpr int kSteps = 40;

/// A run rolling at its start (the wheels' initial states are not zero).
SimConfig rolling_config() {
  SimConfig c;
  c.maneuver = load_maneuver("lanechange-80-high-mu");
  c.vehicle = vehicle_preset(c.maneuver.default_vehicle);
  return c;
}

/// A command that differs per wheel and per step.
WheelCommandIn command(std::size_t w, int k) {
  return WheelCommandIn{WheelMode::kTorque, 20.0 * static_cast<double>(w + 1) * std::sin(0.2 * k), 0.0, 0.0};
}
double speed(std::size_t w, int k) {
  return 60.0 + 0.5 * static_cast<double>(w) + 0.01 * k;
}

TEST(WheelHost, ParsesTheWheelListInItsOrder) {
  EXPECT_EQ(WheelHost::parse("fl"), (std::vector<std::size_t>{0}));
  EXPECT_EQ(WheelHost::parse("rr,fl,fr,rl"), (std::vector<std::size_t>{3, 0, 1, 2}));
  EXPECT_THROW(WheelHost::parse("fl,fl"), std::invalid_argument);
  EXPECT_THROW(WheelHost::parse("fl,xx"), std::invalid_argument);
  EXPECT_THROW(WheelHost::parse(""), std::invalid_argument);
}

TEST(WheelHost, NamesOneWheelAndFourWheels) {
  EXPECT_EQ(WheelHost::name({1}), "wheel-fr");
  EXPECT_EQ(WheelHost::identity({1}), "wheel=fr");
  EXPECT_EQ(WheelHost::indices({1}), (std::vector<std::uint16_t>{1}));
  const std::vector<std::size_t> four{0, 1, 2, 3};
  EXPECT_EQ(WheelHost::name(four), "wheel-flfrrlrr");
  EXPECT_EQ(WheelHost::identity(four), "wheel=fl,fr,rl,rr");
  EXPECT_EQ(WheelHost::indices(four), (std::vector<std::uint16_t>{0, 1, 2, 3}));
}

TEST(WheelHost, EachHostedWheelStartsAtEv4wdSimsInitialState) {
  const SimConfig cfg = rolling_config();
  ASSERT_GT(cfg.maneuver.initial_speed_m_s, 0.0);
  const WheelHost host(cfg, {0, 1, 2, 3});
  const VehiclePlant plant(cfg.vehicle);
  const VehicleState start = plant.rolling_state(cfg.maneuver.initial_speed_m_s);
  ASSERT_EQ(host.size(), 4U);
  for (std::size_t i = 0; i < host.size(); ++i) {
    const HostedDrive& d = host.drive(i);
    const WheelUnit unit(cfg.vehicle.drives[i], cfg.wheel);
    const WheelUnitState expected =
        initial_wheel_state(unit, plant, cfg.vehicle, cfg.maneuver.initial_speed_m_s, i, start);
    EXPECT_EQ(d.wheel, i);
    EXPECT_EQ(d.k, 0U);
    EXPECT_EQ(d.omega_last_rad_s, start.omega_rad_s[i]);
    EXPECT_EQ(d.inverter.state().torque_mean_nm, expected.torque_mean_nm);
    EXPECT_EQ(d.inverter.state().i_q_meas_a, expected.i_q_meas_a);
    EXPECT_GT(d.inverter.state().torque_mean_nm, 0.0);  // rolling: the torque that holds the speed
  }
}

TEST(WheelHost, FourHostedWheelsStepExactlyAsEachHostedAlone) {
  const SimConfig cfg = rolling_config();
  for (std::size_t w = 0; w < kWheels; ++w) {
    WheelHost again(cfg, {0, 1, 2, 3});
    WheelHost alone(cfg, {w});
    for (int k = 0; k < kSteps; ++k) {
      WheelStepOutput in_four;
      for (std::size_t i = 0; i < kWheels; ++i) {
        const WheelStepOutput o = again.step(i, command(i, k), speed(i, k));
        if (i == w) {
          in_four = o;
        }
      }
      const WheelStepOutput by_itself = alone.step(0, command(w, k), speed(w, k));
      EXPECT_EQ(in_four.motor.e_in_j, by_itself.motor.e_in_j) << "wheel " << w << " step " << k;
      EXPECT_EQ(in_four.motor.e_copper_j, by_itself.motor.e_copper_j);
      EXPECT_EQ(in_four.limits.max_nm, by_itself.limits.max_nm);
      EXPECT_EQ(again.drive(w).inverter.state().torque_mean_nm, alone.drive(0).inverter.state().torque_mean_nm);
      EXPECT_EQ(again.drive(w).omega_last_rad_s, speed(w, k));
    }
  }
}

TEST(WheelHost, AFaultStrikesOnlyTheWheelItIsInjectedInto) {
  const SimConfig cfg = rolling_config();
  WheelHost faulty(cfg, {0, 1, 2, 3});
  WheelHost healthy(cfg, {0, 1, 2, 3});
  WheelFault lost;
  lost.kind = WheelFaultKind::kTorqueLost;
  faulty.drive(2).inverter.inject(lost);
  for (int k = 0; k < kSteps; ++k) {
    for (std::size_t i = 0; i < kWheels; ++i) {
      const WheelStepOutput a = faulty.step(i, command(i, k), speed(i, k));
      const WheelStepOutput b = healthy.step(i, command(i, k), speed(i, k));
      if (i == 2) {
        EXPECT_NE(a.health & wheel_health::kTorqueLost, 0U);
      } else {
        EXPECT_EQ(a.motor.e_in_j, b.motor.e_in_j);
        EXPECT_EQ(a.health, b.health);
      }
    }
  }
  EXPECT_LT(std::abs(faulty.drive(2).inverter.state().torque_mean_nm), 1.0);
}

TEST(WheelHost, AFaultInForceIsTakenOnceAndOnlyByItsWheel) {
  WheelHost host(rolling_config(), {1, 3});
  WheelFault derated;
  derated.kind = WheelFaultKind::kDerated;
  derated.fraction = 0.5;
  EXPECT_TRUE(host.inject_fault(1, derated)) << "a new fault";
  EXPECT_FALSE(host.inject_fault(1, derated)) << "the fault in force, signalled again: no change";
  EXPECT_EQ(host.drive(1).inverter.fault().kind, WheelFaultKind::kDerated);
  EXPECT_EQ(host.drive(1).inverter.fault().fraction, 0.5);
  EXPECT_EQ(host.drive(0).inverter.fault().kind, WheelFaultKind::kNone) << "the other hosted wheel is untouched";
  EXPECT_TRUE(host.inject_fault(1, WheelFault{})) << "cleared";
  EXPECT_EQ(host.drive(1).inverter.fault().kind, WheelFaultKind::kNone);
}

TEST(WheelHost, TheProcessStepIsTheLeastOfItsWheelsAndTheLimitsAtStepZeroAreAtTheStartSpeed) {
  const SimConfig cfg = rolling_config();
  WheelHost host(cfg, {0, 3});
  constexpr std::uint64_t kRunSteps = 100;
  EXPECT_EQ(host.next_step(kRunSteps), 0U);
  host.drive(0).k = 7;
  host.drive(1).k = 5;
  EXPECT_EQ(host.next_step(kRunSteps), 5U);
  host.drive(1).k = 200;
  host.drive(0).k = 200;
  EXPECT_EQ(host.next_step(kRunSteps), kRunSteps);
  const WheelStepOutput none{};
  const TorqueLimits at_start = host.reported_limits(1, none, 0);
  EXPECT_EQ(at_start.max_nm, host.drive(1).inverter.torque_limits(host.drive(1).omega_last_rad_s).max_nm);
  EXPECT_GT(at_start.max_nm, 0.0);
  EXPECT_EQ(host.reported_limits(1, none, 3).max_nm, 0.0);  // later: the step's own
}

}  // namespace
}  // namespace ev4wd

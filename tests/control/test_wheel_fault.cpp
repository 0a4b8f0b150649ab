// A wheel's own faults (docs/faults.md): their signal encoding and what a faulty inverter does with a command.
#include <gtest/gtest.h>

#include <cstdint>

#include "control/wheel_fault.hpp"

namespace ev4wd {
namespace {

TEST(WheelFault, SignalValueRoundTripsAndTheInverterObeysItsFailureMode) {
  for (const WheelFaultKind k : {WheelFaultKind::kTorqueLost, WheelFaultKind::kTorqueStuck, WheelFaultKind::kDerated}) {
    const WheelFault f{k, 0.37, 0b0100U};
    const WheelFault g = decode_wheel_fault(encode_wheel_fault(f));
    EXPECT_EQ(g.kind, k);
    EXPECT_EQ(g.wheel_mask, 0b0100U);
    EXPECT_DOUBLE_EQ(g.fraction, 0.37);
  }
  EXPECT_EQ(decode_wheel_fault(0).kind, WheelFaultKind::kNone);
  EXPECT_EQ(decode_wheel_fault(0).fraction, 1.0) << "no fault: the full limits (and no change seen by the wheel)";
  const TorqueLimits lim{200.0, -150.0};
  const WheelCommandIn cmd{WheelMode::kTorque, 180.0, 0.0, 0.0};
  EXPECT_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kTorqueLost, 1.0, 1U}, cmd, 50.0, 60.0, lim).torque_nm, 0.0);
  EXPECT_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kTorqueStuck, 1.0, 1U}, cmd, 50.0, 60.0, lim).torque_nm, 50.0);
  EXPECT_DOUBLE_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kDerated, 0.5, 1U}, cmd, 50.0, 60.0, lim).torque_nm,
                   100.0);
  const WheelCommandIn braking{WheelMode::kTorque, -140.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(apply_wheel_fault(WheelFault{WheelFaultKind::kDerated, 0.5, 1U}, braking, 0.0, 0.0, lim).torque_nm,
                   -75.0);
  const std::uint32_t h = wheel_fault_health(WheelFault{WheelFaultKind::kDerated, 0.4, 1U});
  EXPECT_NE(h & wheel_health::kDerated, 0U);
  EXPECT_DOUBLE_EQ(derate_fraction(h), 0.4);
  EXPECT_EQ(derate_fraction(0), 1.0);
}

}  // namespace
}  // namespace ev4wd

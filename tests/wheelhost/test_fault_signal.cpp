// The fault signal's values (WheelFaultSignal::receive, as the handler calls it): a fault for the wheels it names,
// a clear for them, and 0 clearing every wheel.
#include <gtest/gtest.h>

#include "wheelhost/fault_signal.hpp"

namespace ev4wd {
namespace {

WheelFault fault(WheelFaultKind kind, std::uint32_t mask, double fraction = 1.0) {
  WheelFault f;
  f.kind = kind;
  f.wheel_mask = mask;
  f.fraction = fraction;
  return f;
}

TEST(WheelFaultSignal, NoSignalNoFault) {
  const WheelFaultSignal s;
  for (std::size_t w = 0; w < 4; ++w) {
    EXPECT_EQ(s.fault(w).kind, WheelFaultKind::kNone);
    EXPECT_EQ(s.fault(w).fraction, 1.0);
  }
}

TEST(WheelFaultSignal, AFaultStrikesTheWheelsItNames) {
  WheelFaultSignal s;
  s.receive(encode_wheel_fault(fault(WheelFaultKind::kDerated, 0b0101, 0.4)));
  EXPECT_EQ(s.fault(0).kind, WheelFaultKind::kDerated);
  EXPECT_DOUBLE_EQ(s.fault(0).fraction, 0.4);
  EXPECT_EQ(s.fault(1).kind, WheelFaultKind::kNone);
  EXPECT_EQ(s.fault(2).kind, WheelFaultKind::kDerated);
  EXPECT_EQ(s.fault(3).kind, WheelFaultKind::kNone);
  s.receive(encode_wheel_fault(fault(WheelFaultKind::kTorqueStuck, 0b0010)));
  EXPECT_EQ(s.fault(1).kind, WheelFaultKind::kTorqueStuck);
  EXPECT_EQ(s.fault(0).kind, WheelFaultKind::kDerated);  // the others keep theirs
}

TEST(WheelFaultSignal, AClearForSomeWheelsAndZeroForEvery) {
  WheelFaultSignal s;
  s.receive(encode_wheel_fault(fault(WheelFaultKind::kTorqueLost, 0b1111)));
  s.receive(encode_wheel_fault(fault(WheelFaultKind::kNone, 0b0001)));
  EXPECT_EQ(s.fault(0).kind, WheelFaultKind::kNone);
  EXPECT_EQ(s.fault(1).kind, WheelFaultKind::kTorqueLost);
  s.receive(0);
  for (std::size_t w = 0; w < 4; ++w) {
    EXPECT_EQ(s.fault(w).kind, WheelFaultKind::kNone);
  }
}

}  // namespace
}  // namespace ev4wd

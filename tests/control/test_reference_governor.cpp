// Motion's reference governor (docs/faults.md): told by the allocator that part of its last Fx could not be given,
// the speed controller lowers its reference by it instead of integrating an error the wheels cannot close.
#include <gtest/gtest.h>

#include <algorithm>

#include "control/motion.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd {
namespace {

// The reference governor: told that u of its last demand could not be given, the speed controller asks u less
// (delta += u / (m_eff kp)) and holds its integrator; with nothing said it is the plain controller, bit for bit.
TEST(ReferenceGovernor, TakesTheUnallocatedForceOffTheNextDemandAndHoldsTheIntegrator) {
  const VehicleParams v = vehicle_a();
  const Maneuver m = load_maneuver("accel-lanechange-decel");
  const MotionController c(v, m, MotionParams{});
  VehicleState s{};
  s.vx_m_s = 10.0;
  MotionState plain{};
  MotionState told{};
  MotionState quiet{};
  const MotionDemandOut d0 = c.step(plain, 3.0, s, 1e-3);
  const MotionDemandOut q0 = c.step(quiet, 3.0, s, 1e-3, AllocationFeedback{});
  EXPECT_EQ(d0.fx_total_n, q0.fx_total_n);
  EXPECT_EQ(plain.speed_error_integral_m_s, quiet.speed_error_integral_m_s);
  // Within the governor's rate (m_eff kp governor_max_rate ts per step), u is taken off at once.
  const MotionParams mp{};
  const double u = 0.5 * v.effective_mass_kg() * mp.speed_kp_1_s * mp.governor_max_rate_m_s2 * 1e-3;
  const MotionDemandOut t0 = c.step(told, 3.0, s, 1e-3, AllocationFeedback{true, u});
  // u less, and the integral term the plain controller added this step (m_eff ki e_v ts) not added
  const double integral_term = v.effective_mass_kg() * MotionParams{}.speed_ki_1_s2 * plain.speed_error_integral_m_s;
  EXPECT_NEAR(d0.fx_total_n - t0.fx_total_n, u + integral_term, 1e-6);
  EXPECT_EQ(told.speed_error_integral_m_s, 0.0) << "no wind-up on an error the wheels cannot close";
  EXPECT_LT(t0.vx_ref_governed_m_s, t0.vx_ref_m_s);
  EXPECT_EQ(t0.vx_ref_m_s, d0.vx_ref_m_s) << "the profile's reference is still reported as such";
  // Once the allocator gives everything again, the offset returns at governor_recovery_m_s2, not at once.
  const double offset = told.speed_ref_offset_m_s;
  static_cast<void>(c.step(told, 3.001, s, 1e-3, AllocationFeedback{}));
  EXPECT_NEAR(told.speed_ref_offset_m_s, offset - MotionParams{}.governor_recovery_m_s2 * 1e-3, 1e-12);
}

// A burst of shortfall (seven ticks of 670 N: the wheel states of two live wheels late on a loaded machine, as
// measured in a wheel-kill run) lowers the reference at the governor's rate only: the next demand loses about
// 80 N (m_eff kp r ts per tick, m_eff 1155 kg), not the 4700 N the burst summed to (which stopped the
// acceleration for 0.4 s).
TEST(ReferenceGovernor, ABurstOfLateTicksMovesTheReferenceAtItsRateOnly) {
  const VehicleParams v = vehicle_a();
  const MotionController c(v, load_maneuver("accel-lanechange-decel"), MotionParams{});
  VehicleState s{};
  s.vx_m_s = 10.0;
  MotionState plain{};
  MotionState told{};
  MotionDemandOut d;
  MotionDemandOut t;
  for (int k = 0; k < 7; ++k) {
    d = c.step(plain, 3.0, s, 1e-3);
    t = c.step(told, 3.0, s, 1e-3, AllocationFeedback{true, 670.0});
  }
  const MotionParams mp{};
  EXPECT_NEAR(told.speed_ref_offset_m_s, 7 * mp.governor_max_rate_m_s2 * 1e-3, 1e-12);
  const double integral_terms = v.effective_mass_kg() * mp.speed_ki_1_s2 * plain.speed_error_integral_m_s;
  EXPECT_LT(d.fx_total_n - t.fx_total_n, 150.0 + integral_terms);
  EXPECT_GT(t.fx_total_n, 0.5 * d.fx_total_n) << "the vehicle keeps accelerating";
}

// Statuses that keep saying "saturated" (a stall: late, in bursts) cannot push the reference past the vehicle.
TEST(ReferenceGovernor, TheGovernedReferenceStaysWithinOneMetrePerSecondOfTheVehicle) {
  const VehicleParams v = vehicle_a();
  const MotionController c(v, load_maneuver("accel-lanechange-decel"), MotionParams{});
  VehicleState s{};
  s.vx_m_s = 10.0;
  MotionState st{};
  MotionDemandOut d;
  for (int k = 0; k < 1000; ++k) {  // 1 s: longer than the governor's rate needs to reach the bound
    d = c.step(st, 3.0, s, 1e-3, AllocationFeedback{true, 5000.0});
  }
  EXPECT_NEAR(st.speed_ref_offset_m_s, std::max(0.0, d.vx_ref_m_s - s.vx_m_s) + 1.0, 1e-12);
  EXPECT_NEAR(d.vx_ref_governed_m_s, s.vx_m_s - 1.0, 1e-9);
}

}  // namespace
}  // namespace ev4wd

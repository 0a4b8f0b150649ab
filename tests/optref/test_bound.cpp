// The energy lower bound: demand of the reference motion, the integration rule, and bound <= equal split.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "model/pmsm.hpp"
#include "optref/bound.hpp"
#include "optref/vehicle_setup.hpp"
#include "params/presets.hpp"

namespace ev4wd::optref {
namespace {

Maneuver constant_speed(double v_m_s, double duration_s) {
  Maneuver m;
  m.name = "constant";
  m.duration_s = duration_s;
  m.initial_speed_m_s = v_m_s;
  m.speed_m_s = PiecewiseLinear({0.0}, {v_m_s});
  return m;
}

TEST(EnergyBound, ReferenceDemandAtConstantSpeedIsDragPlusRolling) {
  const VehicleParams p = vehicle_a();
  constexpr double kV = 15.0;
  const DemandTrace t = reference_demand(p, constant_speed(kV, 1.0));
  ASSERT_EQ(t.samples.size(), 1000U);
  const double drag = 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2 * kV * kV;
  const double rolling = p.rolling_coefficient * p.mass_kg * kGravity_m_s2 * std::tanh(kV / 0.05);
  for (const DemandSample& s : t.samples) {
    EXPECT_DOUBLE_EQ(s.demand.speed_m_s, kV);
    EXPECT_NEAR(s.demand.fx_n, drag + rolling, 1e-9);
    EXPECT_DOUBLE_EQ(s.demand.mz_nm, 0.0);
  }
}

TEST(EnergyBound, ReferenceDemandCarriesTheAccelerationFeedforward) {
  const VehicleParams p = vehicle_a();
  Maneuver m = constant_speed(10.0, 2.0);
  m.speed_m_s = PiecewiseLinear({0.0, 2.0}, {10.0, 12.0});  // 1 m/s^2
  const DemandTrace t = reference_demand(p, m);
  const DemandSample& s = t.samples[1000];
  const double v = 11.0;
  const double drag = 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2 * v * v;
  const double rolling = p.rolling_coefficient * p.mass_kg * kGravity_m_s2;
  EXPECT_NEAR(s.demand.speed_m_s, v, 1e-12);
  EXPECT_NEAR(s.demand.fx_n, p.effective_mass_kg() * 1.0 + drag + rolling, 1e-6);
}

TEST(EnergyBound, ConstantDemandIntegratesExactlyAndBelowTheEqualSplit) {
  const VehicleSetup v = vehicle_setup(vehicle_a());
  DemandTrace t;
  t.dt_s = 1e-3;
  for (int k = 0; k < 1000; ++k) {
    t.samples.push_back(DemandSample{k * 1e-3, Demand{13.9, 500.0, 300.0}});
  }
  BoundOptions o;
  o.stride = 100;
  const BoundResult r = energy_bound(v, t, o);
  AllocationSolver solver;
  const AllocationSolution s = solver.solve(make_problem(v, Demand{13.9, 500.0, 300.0}));
  ASSERT_TRUE(is_solved(s.status));
  EXPECT_EQ(r.samples, 10);
  EXPECT_EQ(r.solved, 10);
  EXPECT_NEAR(r.bound_j, s.power_w * 1.0, 1e-3);
  EXPECT_NEAR(r.bound_coarse_j, r.bound_j, 1e-3);
  EXPECT_NEAR(r.mechanical_j, 500.0 * 13.9, 1e-6);
  EXPECT_LT(r.bound_j, r.equal_split_j);
  EXPECT_LT(r.bound_zero_yaw_j, r.bound_j);  // the yaw moment costs energy
  EXPECT_GT(r.bound_j, r.mechanical_j);      // losses are positive
}

TEST(EnergyBound, ADemandBeyondTheDrivesIsBoundedAtWhatTheyGive) {
  // 3000 N at 50 km/h is beyond vehicle-a's four drives (about 1350 N): the block is solved at the demand cut to
  // the drives' torque limits (i_dt = 0), as every strategy's shared guard cuts it, and counted as saturated.
  const VehicleParams p = vehicle_a();
  const VehicleSetup v = vehicle_setup(p);
  DemandTrace t;
  t.dt_s = 0.5;
  t.samples = {DemandSample{0.0, Demand{13.9, 3000.0, 0.0}}, DemandSample{0.5, Demand{13.9, 3000.0, 0.0}}};
  BoundOptions o;
  o.stride = 1;
  o.zero_yaw_variant = false;
  const BoundResult r = energy_bound(v, t, o);
  EXPECT_EQ(r.saturated, 2);
  EXPECT_EQ(r.infeasible, 0);
  EXPECT_EQ(r.solved, 2);
  double fx_max = 0.0;
  for (std::size_t j = 0; j < kWheels; ++j) {
    const double t_max =
        PmsmCircuit(p.drives[j].motor, p.drives[j].inverter).torque_limits(13.9 / p.wheel_radius_m).max_nm;
    fx_max += std::min(t_max, v.mu * v.fz_n[j] * p.wheel_radius_m) / p.wheel_radius_m;
  }
  ASSERT_LT(fx_max, 3000.0);
  AllocationSolver solver;
  const AllocationSolution s = solver.solve(make_problem(v, Demand{13.9, fx_max, 0.0}));
  ASSERT_TRUE(is_solved(s.status));
  EXPECT_NEAR(r.bound_j, s.power_w * 1.0, 1e-3 * s.power_w);
  EXPECT_NEAR(r.mechanical_j, fx_max * 13.9, 1e-6 * r.mechanical_j);  // Fx v of what the drives give
  EXPECT_GT(r.bound_j, r.mechanical_j);                               // and the losses on top
}

}  // namespace
}  // namespace ev4wd::optref

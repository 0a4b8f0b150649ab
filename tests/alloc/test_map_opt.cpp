// map-opt: the offline optimal map used online. Refuses maps of other parameters at setup, falls back outside the
// grid, realises the map's d-axis through the FOC's loss-minimising policy, and on vehicle A (rear pair with
// series resistors) puts more torque on the front pair and uses less energy than `even`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "alloc/map_opt.hpp"
#include "control/foc.hpp"
#include "optref/optimal_map.hpp"
#include "optref/vehicle_setup.hpp"
#include "params/params_io.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"

namespace ev4wd {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("ev4wd_map_opt_" + std::to_string(::getpid()) + "_" + name);
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

optref::OptimalMap build(const VehicleParams& p, const optref::MapGrid& g) {
  optref::MapBuildOptions o;
  o.progress = false;
  o.workers = 1;
  return optref::build_map(optref::vehicle_setup(p), g, optref::vehicle_fingerprint(p), o);
}

optref::MapGrid tiny_grid() {
  optref::MapGrid g;
  g.speed_m_s = optref::GridAxis{13.0, 14.0, 2};
  g.fx_n = optref::GridAxis{0.0, 200.0, 3};
  g.mz_nm = optref::GridAxis{-100.0, 100.0, 3};
  return g;
}

/// Covers accel-lanechange-decel on vehicle A (40..50 km/h; demand Fx -380..720 N, Mz -110..100 N m in an `even`
/// run) with 1 m/s, 100 N and 50 N m spacing: 630 points, about 3 s of Ipopt.
optref::MapGrid accel_lanechange_grid() {
  optref::MapGrid g;
  g.speed_m_s = optref::GridAxis{10.5, 14.5, 5};
  g.fx_n = optref::GridAxis{-500.0, 800.0, 14};
  g.mz_nm = optref::GridAxis{-200.0, 200.0, 9};
  return g;
}

AllocationInput cruise_input(const VehicleParams& p, double vx, double fx, double mz) {
  AllocationInput in;
  in.vx_m_s = vx;
  in.fx_demand_n = fx;
  in.mz_demand_nm = mz;
  for (std::size_t w = 0; w < kWheels; ++w) {
    in.fz_n[w] = p.static_load_n(w);
    in.wheels[w].omega_rad_s = vx / p.wheel_radius_m;
    in.wheels[w].limits = PmsmCircuit(p.drives[w].motor, p.drives[w].inverter).torque_limits(vx / p.wheel_radius_m);
  }
  return in;
}

TEST(MapOpt, RefusesAMapBuiltForVehicleB) {
  const auto path = temp_path("b.map");
  optref::save_map(build(vehicle_b(), tiny_grid()), path);
  try {
    (void)make_strategy("map-opt", StrategyContext{vehicle_a(), 1e-3, path.string()});
    FAIL() << "a vehicle-b map was accepted for vehicle-a";
  } catch (const optref::MapFingerprintMismatch& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(params_fingerprint(vehicle_b())), std::string::npos) << what;
    EXPECT_NE(what.find(params_fingerprint(vehicle_a())), std::string::npos) << what;
    EXPECT_NE(what.find("rebuild the map"), std::string::npos) << what;
  }
  std::filesystem::remove(path);
}

TEST(MapOpt, RefusesAMapWhenTheParameterFileChanged) {
  const std::string yaml = read_text(std::string(EV4WD_SOURCE_DIR) + "/deploy/params/vehicle-a.yaml");
  const VehicleParams from_file = parse_vehicle_params(yaml, "vehicle-a.yaml");
  const auto path = temp_path("a.map");
  optref::save_map(build(from_file, tiny_grid()), path);
  EXPECT_NO_THROW((void)make_strategy("map-opt", StrategyContext{from_file, 1e-3, path.string()}));
  VehicleParams changed = from_file;
  changed.drives[2].inverter.series_r_ohm = 0.10;  // one number of the file edited
  EXPECT_THROW((void)make_strategy("map-opt", StrategyContext{changed, 1e-3, path.string()}),
               optref::MapFingerprintMismatch);
  std::filesystem::remove(path);
}

TEST(MapOpt, NeedsAMapPath) {
  EXPECT_THROW((void)make_strategy("map-opt", StrategyContext{vehicle_a(), 1e-3, ""}), std::invalid_argument);
  EXPECT_THROW((void)make_strategy("map-opt", StrategyContext{vehicle_a(), 1e-3, "/nonexistent/x.map"}),
               optref::MapFormatError);
}

TEST(MapOpt, InsideTheGridFollowsTheMapOutsideFallsBackToEven) {
  const VehicleParams p = vehicle_a();
  const auto path = temp_path("a2.map");
  const optref::OptimalMap m = build(p, tiny_grid());
  optref::save_map(m, path);
  auto s = make_strategy("map-opt", StrategyContext{p, 1e-3, path.string()});
  auto even = make_strategy("even", StrategyContext{p, 1e-3});
  std::filesystem::remove(path);

  const AllocationOutput in_grid = s->allocate(cruise_input(p, 13.5, 100.0, 25.0));
  const optref::MapQuery q = optref::interpolate(m, optref::Demand{13.5, 100.0, 25.0});
  ASSERT_TRUE(q.valid);
  EXPECT_EQ(in_grid.status & alloc_status::kFallback, 0U);
  for (std::size_t w = 0; w < kWheels; ++w) {
    EXPECT_DOUBLE_EQ(in_grid.torque_planned_nm[w], q.torque_nm[w]);
    EXPECT_EQ(in_grid.commands[w].mode, WheelMode::kTorque);
  }
  EXPECT_NEAR(in_grid.fx_unallocated_n, 0.0, 1e-3);
  EXPECT_NEAR(in_grid.mz_unallocated_nm, 0.0, 1e-3);

  for (const AllocationInput& out_of_grid : {cruise_input(p, 20.0, 100.0, 25.0), cruise_input(p, 13.5, 900.0, 0.0)}) {
    const AllocationOutput a = s->allocate(out_of_grid);
    const AllocationOutput b = even->allocate(out_of_grid);
    EXPECT_NE(a.status & alloc_status::kFallback, 0U);
    for (std::size_t w = 0; w < kWheels; ++w) {
      EXPECT_DOUBLE_EQ(a.torque_planned_nm[w], b.torque_planned_nm[w]);
    }
  }
}

TEST(MapOpt, ATorquePastItsLimitMovesToTheSameSidePartnerKeepingTheDemand) {
  const VehicleParams p = vehicle_a();
  const auto path = temp_path("a3.map");
  const optref::OptimalMap m = build(p, tiny_grid());
  optref::save_map(m, path);
  auto s = make_strategy("map-opt", StrategyContext{p, 1e-3, path.string()});
  std::filesystem::remove(path);
  AllocationInput in = cruise_input(p, 13.5, 150.0, 60.0);
  const optref::MapQuery q = optref::interpolate(m, optref::Demand{13.5, 150.0, 60.0});
  constexpr double kExcessNm = 3.0;
  in.wheels[1].limits.max_nm = q.torque_nm[1] - kExcessNm;  // FR a little short of the map's torque
  const AllocationOutput a = s->allocate(in);
  EXPECT_EQ(a.status & alloc_status::kFallback, 0U);
  EXPECT_DOUBLE_EQ(a.torque_planned_nm[1], in.wheels[1].limits.max_nm);
  EXPECT_NEAR(a.torque_planned_nm[3], q.torque_nm[3] + kExcessNm, 1e-12);  // RR takes it
  EXPECT_DOUBLE_EQ(a.torque_planned_nm[0], q.torque_nm[0]);
  EXPECT_DOUBLE_EQ(a.torque_planned_nm[2], q.torque_nm[2]);
  EXPECT_NEAR(a.fx_unallocated_n, 0.0, 1e-3);
  EXPECT_NEAR(a.mz_unallocated_nm, 0.0, 1e-3);
}

TEST(MapOpt, CellNextToInfeasibleCornersIsUsedOnlyWhileTheyCarryLittleWeight) {
  // At 2 m/s, Fx = 1300 N with Mz = -50 N m asks (R Fx - 2 R Mz / d) / 2 = 204 N m of the left pair, beyond its
  // current limit (2 x 100.3 N m); the other three corners solve.
  const VehicleParams p = vehicle_a();
  optref::MapGrid g;
  g.speed_m_s = optref::GridAxis{2.0, 2.0, 1};
  g.fx_n = optref::GridAxis{1250.0, 1300.0, 2};
  g.mz_nm = optref::GridAxis{-50.0, 0.0, 2};
  const optref::OptimalMap m = build(p, g);
  ASSERT_EQ(m.at(0, 1, 0).status, optref::SolveStatus::infeasible);
  ASSERT_TRUE(optref::is_solved(m.at(0, 0, 0).status));
  ASSERT_TRUE(optref::is_solved(m.at(0, 0, 1).status));
  ASSERT_TRUE(optref::is_solved(m.at(0, 1, 1).status));
  const auto path = temp_path("edge.map");
  optref::save_map(m, path);
  auto s = make_strategy("map-opt", StrategyContext{p, 1e-3, path.string()});
  std::filesystem::remove(path);

  const AllocationOutput near_face = s->allocate(cruise_input(p, 2.0, 1260.0, -1.0));  // weight 0.2 * 1/50
  EXPECT_EQ(near_face.status & alloc_status::kFallback, 0U);
  EXPECT_NEAR(near_face.fx_unallocated_n, 0.0, 1e-3);  // the B^+ correction restores the demand
  EXPECT_NEAR(near_face.mz_unallocated_nm, 0.0, 1e-3);
  EXPECT_GT(near_face.torque_planned_nm[0], near_face.torque_planned_nm[2]);  // still the optimum's front bias

  const AllocationOutput deep = s->allocate(cruise_input(p, 2.0, 1295.0, -45.0));  // weight 0.9 * 0.9
  EXPECT_NE(deep.status & alloc_status::kFallback, 0U);
}

TEST(MapOpt, MapDAxisCurrentIsTheFocLossMinimisingOne) {
  // Motor set A has Ld = Lq: at a wheel's torque the optimum's i_dt minimises copper + iron loss at that i_qt,
  // which is the FOC's closed form, so DAxisPolicy::kLossMinimising realises the map's d-axis exactly.
  const VehicleParams p = vehicle_a();
  optref::AllocationSolver solver;
  FocParams fp;
  fp.d_axis = DAxisPolicy::kLossMinimising;
  for (const optref::Demand d :
       {optref::Demand{13.9, 500.0, 300.0}, optref::Demand{8.0, -300.0, 0.0}, optref::Demand{25.0, 200.0, -150.0}}) {
    const optref::AllocationSolution s = solver.solve(optref::make_problem(optref::vehicle_setup(p), d));
    ASSERT_TRUE(optref::is_solved(s.status));
    ASSERT_LT(s.max_current_ratio, 0.99);  // no limit active: the interior optimum
    for (std::size_t w = 0; w < kWheels; ++w) {
      const FocController foc(p.drives[w], fp);
      EXPECT_NEAR(s.i_dt_a[w], foc.loss_minimising_i_dt(s.i_qt_a[w], d.speed_m_s / p.wheel_radius_m), 1e-3)
          << "wheel " << w << " at " << d.speed_m_s << " m/s";
    }
  }
}

struct RunTotals {
  double energy_j = 0.0;
  double front_abs_torque_nm_s = 0.0;
  double rear_abs_torque_nm_s = 0.0;
  std::uint64_t fallback_steps = 0;
};

RunTotals run(const std::string& strategy, const std::string& map_path) {
  SimConfig c;
  c.maneuver = load_maneuver("accel-lanechange-decel");
  c.vehicle = vehicle_a();
  c.vehicle_source = "vehicle-a";
  c.strategy = strategy;
  c.map_path = map_path;
  Simulation sim(c);
  RunTotals t;
  sim.run([&t](const StepRecord& r) {
    t.front_abs_torque_nm_s += (std::abs(r.torque_nm[0]) + std::abs(r.torque_nm[1])) * 1e-3;
    t.rear_abs_torque_nm_s += (std::abs(r.torque_nm[2]) + std::abs(r.torque_nm[3])) * 1e-3;
  });
  t.energy_j = sim.ledger().energy().in_j;
  t.fallback_steps = sim.ledger().status_count(alloc_status::kFallback);
  return t;
}

TEST(MapOpt, VehicleAFrontPairCarriesMoreAndEnergyBeatsEvenOnAccelLaneChangeDecel) {
  const auto path = temp_path("alc.map");
  optref::save_map(build(vehicle_a(), accel_lanechange_grid()), path);
  const RunTotals map_opt = run("map-opt", path.string());
  const RunTotals even = run("even", "");
  std::filesystem::remove(path);
  EXPECT_EQ(map_opt.fallback_steps, 0U);  // the grid covers the whole maneuver
  // The rear motors' series resistors make rear torque dearer: the optimum shifts torque to the front.
  EXPECT_GT(map_opt.front_abs_torque_nm_s, 1.3 * map_opt.rear_abs_torque_nm_s);
  EXPECT_NEAR(even.front_abs_torque_nm_s, even.rear_abs_torque_nm_s, 0.02 * even.rear_abs_torque_nm_s);
  // Measured: 57.86 kJ against 59.19 kJ. Ask for at least 1 % less.
  EXPECT_LT(map_opt.energy_j, 0.99 * even.energy_j);
}

}  // namespace
}  // namespace ev4wd

// mpc-motor (seed 000 eqs. 13-17) and static-qp: QPs from a real run against Ipopt, hard cases, the paper's claims.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "alloc/mpc_motor.hpp"
#include "alloc/static_qp.hpp"
#include "ipopt_reference.hpp"
#include "params/presets.hpp"
#include "qp_checks.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"

namespace ev4wd {
namespace {

SimConfig config(const std::string& strategy) {
  SimConfig c;
  c.maneuver = load_maneuver("accel-lanechange-decel");
  c.vehicle = vehicle_a();
  c.strategy = strategy;
  return c;
}

AllocationInput cruise(double fx_n, double mz_nm) {
  AllocationInput in;
  in.fx_demand_n = fx_n;
  in.mz_demand_nm = mz_nm;
  in.vx_m_s = 13.9;
  const VehicleParams v = vehicle_a();
  for (std::size_t j = 0; j < kWheels; ++j) {
    in.wheels[j].omega_rad_s = 13.9 / v.wheel_radius_m;
    in.wheels[j].limits = PmsmCircuit(v.drives[j].motor, v.drives[j].inverter).torque_limits(in.wheels[j].omega_rad_s);
    in.fz_n[j] = v.static_load_n(j);
  }
  return in;
}

TEST(MpcMotor, QpsRecordedFromARealRunMatchIpopt) {
  // Drive the whole simulation with mpc-motor and check every 400th QP (60 in all, through the lane change).
  SimConfig cfg = config("mpc-motor");
  cfg.maneuver.duration_s = 12.0;
  Simulation sim(cfg);
  const auto& mpc = dynamic_cast<const MpcMotorStrategy&>(sim.strategy());
  int checked = 0;
  while (!sim.finished()) {
    const StepRecord& r = sim.step();
    if (r.step % 200 != 0) {
      continue;
    }
    const qp::Problem& p = mpc.last_problem();
    const qp::testing::IpoptResult ref = qp::testing::solve_with_ipopt(p);
    ASSERT_TRUE(ref.converged) << "step " << r.step;
    const Eigen::VectorXd& x = mpc.solver().solution().x;
    EXPECT_LT(qp::testing::relative_difference(qp::testing::objective(p, x), ref.objective), 1e-6) << r.step;
    EXPECT_LT(qp::testing::scaled_violation(p, x), 1e-8) << r.step;
    ++checked;
  }
  EXPECT_EQ(checked, 60);
}

TEST(MpcMotor, UsesLessEnergyThanTheStaticQpBenchmarkAndFavoursTheEfficientFrontPair) {
  // Seed 000's claim on its maneuver 1, on our plant: less energy, vx tracking square sum at most 1.05x.
  Simulation mpc(config("mpc-motor"));
  mpc.run({});
  Simulation bench(config("static-qp"));
  bench.run({});
  EXPECT_LT(mpc.ledger().energy().in_j, bench.ledger().energy().in_j);
  EXPECT_LE(mpc.ledger().tracking().sse_vx_m2_s2, 1.05 * bench.ledger().tracking().sse_vx_m2_s2);
  EXPECT_GT(mpc.ledger().torques().front_drive_nm, mpc.ledger().torques().rear_drive_nm + 10.0);
  EXPECT_NEAR(bench.ledger().torques().front_drive_nm, bench.ledger().torques().rear_drive_nm, 1.0);
  EXPECT_EQ(mpc.ledger().status_count(alloc_status::kFallback), 0U);
  EXPECT_LT(mpc.ledger().energy().balance_rel_error(), 0.005);
}

TEST(MpcMotor, DemandBeyondTheMotorsGivesTheBestFeasibleAllocationAndReportsTheRest) {
  MpcMotorStrategy s(StrategyContext{vehicle_a(), 1e-3});
  AllocationOutput out;
  for (int k = 0; k < 50; ++k) {
    out = s.allocate(cruise(20000.0, 0.0));  // four 100 N m motors give at most about 1350 N
  }
  EXPECT_FALSE(out.status & alloc_status::kFallback);
  EXPECT_GT(out.fx_unallocated_n, 15000.0);
  EXPECT_LT(out.fx_unallocated_n, 20000.0);
  for (const WheelCommandIn& c : out.commands) {
    EXPECT_EQ(c.mode, WheelMode::kVoltage);
    EXPECT_TRUE(std::isfinite(c.u_d_v) && std::isfinite(c.u_q_v));
  }
}

TEST(MpcMotor, NonFiniteInputIsRejectedAndTheLastSafeCommandHeld) {
  MpcMotorStrategy s(StrategyContext{vehicle_a(), 1e-3});
  const AllocationOutput good = s.allocate(cruise(500.0, 0.0));
  AllocationInput bad = cruise(500.0, 0.0);
  bad.wheels[2].omega_rad_s = std::numeric_limits<double>::quiet_NaN();
  const AllocationOutput held = s.allocate(bad);
  EXPECT_TRUE(held.status & alloc_status::kInputRejected);
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_EQ(held.commands[j].u_q_v, good.commands[j].u_q_v);
  }
}

TEST(MpcMotor, UnsolvableQpFallsBackToTheStaticSplitWithAStatus) {
  MpcMotorStrategy s(StrategyContext{vehicle_a(), 1e-3});
  AllocationInput in = cruise(500.0, 0.0);
  in.wheels[0].i_q_a = 400.0;  // far above the current box: no voltage brings it inside in one step
  const AllocationOutput out = s.allocate(in);
  EXPECT_TRUE(out.status & alloc_status::kFallback);
  for (const WheelCommandIn& c : out.commands) {
    EXPECT_EQ(c.mode, WheelMode::kTorque);
    EXPECT_TRUE(std::isfinite(c.torque_nm));
  }
}

TEST(MpcMotor, ALostWheelGetsNoVoltageAndTheOthersCarryTheDemand) {
  MpcMotorStrategy s(StrategyContext{vehicle_a(), 1e-3});
  AllocationInput in = cruise(600.0, 0.0);
  in.wheels[0].alive = false;
  AllocationOutput out;
  for (int k = 0; k < 30; ++k) {
    out = s.allocate(in);
  }
  EXPECT_EQ(out.commands[0].mode, WheelMode::kSafe);
  EXPECT_NEAR(out.fx_unallocated_n, 0.0, 20.0);
}

TEST(MpcMotor, OptionsAreValidated) {
  StrategyContext ctx{vehicle_a(), 1e-3};
  ctx.options["mpc.horizon"] = 3;
  EXPECT_EQ(MpcMotorStrategy(ctx).params().horizon, 3);
  ctx.options["mpc.horizonn"] = 3;
  EXPECT_THROW(MpcMotorStrategy{ctx}, std::invalid_argument);
  StrategyContext bad{vehicle_a(), 1e-3};
  bad.options["mpc.a"] = 1.5;
  EXPECT_THROW(MpcMotorStrategy{bad}, std::invalid_argument);
}

TEST(MpcMotor, PolygonAndAdhesionOptionsKeepTheVoltageInsideTheCircle) {
  StrategyContext ctx{vehicle_a(), 1e-3};
  ctx.options["mpc.voltage_polygon_sides"] = 12;
  ctx.options["mpc.voltage_box_fraction"] = 1.0;
  ctx.options["mpc.adhesion_limits"] = 1;
  MpcMotorStrategy s(ctx);
  AllocationOutput out;
  for (int k = 0; k < 30; ++k) {
    out = s.allocate(cruise(1200.0, 300.0));
  }
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_LE(std::hypot(out.commands[j].u_d_v, out.commands[j].u_q_v), 300.0 / std::sqrt(3.0) + 1e-6);
  }
}

double max_planned_current_a(const MpcMotorStrategy& s) {
  const Eigen::VectorXd i = s.planned_currents();
  double peak = 0.0;
  for (Eigen::Index r = 0; r + 1 < i.size(); r += 2) {
    peak = std::max(peak, std::hypot(i(r), i(r + 1)));
  }
  return peak;
}

AllocationInput braking_at(double speed_m_s, double fx_n) {
  AllocationInput in = cruise(fx_n, 0.0);
  const VehicleParams v = vehicle_a();
  in.vx_m_s = speed_m_s;
  for (std::size_t j = 0; j < kWheels; ++j) {
    in.wheels[j].omega_rad_s = speed_m_s / v.wheel_radius_m;
    in.wheels[j].limits = PmsmCircuit(v.drives[j].motor, v.drives[j].inverter).torque_limits(in.wheels[j].omega_rad_s);
  }
  return in;
}

TEST(MpcMotor, NoPlannedCurrentLeavesTheDrivesCircleUnderSaturation) {
  // Hard regenerative braking and full acceleration at 120 km/h, far beyond the drives: every current the MPC
  // plans over its horizon stays within i_max (70 A), and the step is flagged saturated.
  const double i_max = vehicle_a().drives[0].motor.i_max_a;
  for (const double fx : {-20000.0, 20000.0}) {
    MpcMotorStrategy s(StrategyContext{vehicle_a(), 1e-3});
    for (int k = 0; k < 30; ++k) {
      const AllocationOutput out = s.allocate(braking_at(120.0 / 3.6, fx));
      ASSERT_EQ(out.status & alloc_status::kFallback, 0U) << fx;
      EXPECT_NE(out.status & alloc_status::kSaturated, 0U) << fx;
      EXPECT_LE(max_planned_current_a(s), i_max * (1.0 + 1e-9)) << fx << " step " << k;
    }
  }
}

TEST(MpcMotor, AQpOutOfIterationsIsAnsweredByThePreviousPlanWhenItStillMeetsEveryConstraint) {
  // An iteration budget too small for a sudden full braking demand: the solve stops at the cap (kMaxIterations),
  // and the plan of the step before, shifted, still meets every constraint of this step, so it is applied
  // (kInaccurate, voltage commands) instead of the static split (UnsolvableQpFallsBackToTheStaticSplitWithAStatus:
  // no plan to shift).
  StrategyContext ctx{vehicle_a(), 1e-3};
  ctx.options["mpc.max_qp_iterations"] = 2;
  MpcMotorStrategy s(ctx);
  AllocationOutput out;
  for (int k = 0; k < 20; ++k) {
    out = s.allocate(cruise(300.0, 0.0));
  }
  ASSERT_EQ(out.status & alloc_status::kFallback, 0U) << "the light demand solves within the budget";
  out = s.allocate(cruise(-20000.0, 0.0));
  EXPECT_EQ(out.status & alloc_status::kFallback, 0U);
  EXPECT_NE(out.status & alloc_status::kInaccurate, 0U);
  for (const WheelCommandIn& c : out.commands) {
    EXPECT_EQ(c.mode, WheelMode::kVoltage);
  }
  const auto diag = s.diagnostics();
  const auto value = [&](const std::string& key) {
    for (const auto& [k, v] : diag) {
      if (k == key) {
        return v;
      }
    }
    return -1.0;
  };
  EXPECT_EQ(value("qp_iteration_caps"), 1.0);
  EXPECT_EQ(value("shifted_plans_applied"), 1.0);
  EXPECT_EQ(value("static_fallbacks"), 0.0);
}

struct WindowRun {
  double planned_peak_a = 0.0;
  double d_axis_excess_a = 0.0;  ///< largest i_d beyond the most-torque-per-ampere share (eq. 12)
  std::uint64_t over_current = 0;
  std::uint64_t saturated = 0;
  std::uint64_t fallback = 0;
  double balance = 0.0;
};

WindowRun run_window(const Maneuver& m, const std::map<std::string, double>& options) {
  SimConfig cfg = config("mpc-motor");
  cfg.maneuver = m;
  cfg.strategy_options = options;
  Simulation sim(cfg);
  const auto& mpc = dynamic_cast<const MpcMotorStrategy&>(sim.strategy());
  std::vector<PmsmControlModel> models;
  for (const DriveParams& d : cfg.vehicle.drives) {
    models.emplace_back(d.motor, d.inverter);
  }
  WindowRun r;
  sim.run([&](const StepRecord& rec) {
    r.planned_peak_a = std::max(r.planned_peak_a, max_planned_current_a(mpc));
    for (std::size_t j = 0; j < kWheels; ++j) {
      // Eq. 12: T = t_d i_d + t_q i_q + t0 with t_d = -1.5 pn psi_f w_e Ls / Rf: on the current circle the most
      // braking torque lies along -(t_d, t_q), a positive i_d of |t_d / t_q| |i_q|. Any more spends current
      // without torque; motoring, no positive i_d helps at all.
      const double w_e = cfg.vehicle.drives[j].motor.pole_pairs * rec.omega_rad_s[j];
      const PmsmDiscreteModel dm = models[j].discretise(w_e, cfg.ts_s);
      const double share = rec.i_q_a[j] < 0.0 ? std::abs(dm.torque_row(0) / dm.torque_row(1)) * -rec.i_q_a[j] : 0.0;
      r.d_axis_excess_a = std::max(r.d_axis_excess_a, rec.i_d_a[j] - share);
    }
  });
  r.over_current = sim.ledger().wheel_health_count(wheel_health::kOverCurrent);
  r.saturated = sim.ledger().status_count(alloc_status::kSaturated);
  r.fallback = sim.ledger().status_count(alloc_status::kFallback);
  r.balance = sim.ledger().energy().balance_rel_error();
  return r;
}

TEST(MpcMotor, OnTheWltcsHardestStretchesNoWheelExceedsItsCurrentAndSaturationIsFlagged) {
  // The WLTC class 3b's stretches where vehicle-a's drives saturate (found from a full static-qp run): the long
  // low-phase acceleration, the medium phase's braking from 60 km/h and the extra-high phase's acceleration at
  // 73 km/h. The MPC never plans a current above i_max, the applied current never exceeds it, a positive d-axis
  // current is never more than the torque-optimal share, the steps whose demand the drives cannot meet are flagged,
  // and the energy balance closes.
  const Maneuver wltc = load_maneuver("wltc-class3b");
  const double i_max = vehicle_a().drives[0].motor.i_max_a;
  for (const auto& [t0, t1] : {std::pair{600.0, 616.0}, std::pair{790.0, 800.0}, std::pair{1535.0, 1545.0}}) {
    SCOPED_TRACE(std::to_string(t0));
    const WindowRun r = run_window(drive_cycle_window(wltc, t0, t1), {});
    EXPECT_EQ(r.over_current, 0U);
    EXPECT_LE(r.planned_peak_a, i_max * (1.0 + 1e-9));
    EXPECT_LE(r.d_axis_excess_a, 2.0);  // A: the polygon's edges and the current transients
    EXPECT_GT(r.saturated, 1000U);
    EXPECT_EQ(r.fallback, 0U);
    EXPECT_LT(r.balance, 0.005);
  }
  // Seed 000's eq. 17 boxes (mpc.current_polygon_sides=0) allow sqrt 2 i_max in their corners; behind the shared
  // guard's cut of the demand they stayed within 70.2 A on these stretches, but only the polygon makes it a
  // guarantee (NoPlannedCurrentLeavesTheDrivesCircleUnderSaturation).
}

}  // namespace
}  // namespace ev4wd

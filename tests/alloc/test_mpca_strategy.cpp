// Seed 001 wired into the simulator: the mpca-slip strategy (C/GMRES and the Ipopt reference), twuo, the LQR
// upper controller of the seed 001 maneuvers, and the summary metrics of eqs. 44-45 and Tables V, VII.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "alloc/mpca_slip.hpp"
#include "alloc/twuo.hpp"
#include "alloc_counter.hpp"
#include "cruise_input.hpp"
#include "model/tire.hpp"
#include "params/presets.hpp"
#include "sim/simulation.hpp"
#include "sim/summary.hpp"

namespace ev4wd {
namespace {

constexpr double kFrictionMargin = 0.85;  // eta of eq. 24 (Table III)
constexpr double kTorqueTolNm = 1e-9;

SimConfig config(const std::string& scenario, const std::string& strategy) {
  SimConfig c;
  c.maneuver = load_maneuver(scenario);
  c.vehicle = vehicle_preset(c.maneuver.default_vehicle);
  c.vehicle_source = c.maneuver.default_vehicle;
  c.strategy = strategy;
  return c;
}

using test_inputs::cruise_input;

bool finite_output(const AllocationOutput& o) {
  bool ok = std::isfinite(o.fx_unallocated_n) && std::isfinite(o.mz_unallocated_nm) && std::isfinite(o.solve_time_us);
  for (std::size_t w = 0; w < kWheels; ++w) {
    ok = ok && std::isfinite(o.commands[w].torque_nm) && std::isfinite(o.torque_planned_nm[w]);
  }
  return ok;
}

TEST(SeedOneManeuvers, AreDrivenByTheLqrUpperController) {
  EXPECT_EQ(load_maneuver("lanechange-80-high-mu").upper_controller, UpperController::kLqrDyc);
  EXPECT_EQ(load_maneuver("lanechange-80-low-mu").upper_controller, UpperController::kLqrDyc);
  EXPECT_EQ(load_maneuver("accel-lanechange-decel").upper_controller, UpperController::kPYaw);
  // The LQR's demand stays inside its own limit (Table III: |dM| <= 4000 N m) and follows eq. 12's reference.
  Simulation sim(config("lanechange-80-high-mu", "even"));
  double max_mz = 0.0;
  double max_ref = 0.0;
  sim.run([&](const StepRecord& r) {
    max_mz = std::max(max_mz, std::abs(r.mz_demand_nm));
    max_ref = std::max(max_ref, std::abs(r.yaw_rate_ref_rad_s));
  });
  EXPECT_LE(max_mz, 4000.0);
  EXPECT_GT(max_mz, 10.0);
  EXPECT_GT(max_ref, 0.05);
  EXPECT_LE(max_ref, 0.85 * 0.85 * kGravity_m_s2 / (80.0 / 3.6) * 1.05);
  EXPECT_NEAR(sim.vehicle_state().y_m, 3.5, 0.3);
}

class MpcaOnLaneChange : public ::testing::TestWithParam<const char*> {};

TEST_P(MpcaOnLaneChange, CommandsStayInsideTheFrictionCircleAndTheSlipEstimateFollowsThePlant) {
  Simulation sim(config(GetParam(), "mpca-slip"));
  const auto& strategy = dynamic_cast<const MpcaSlipStrategy&>(sim.strategy());
  const MagicFormulaTire tire(sim.config().vehicle.tire);
  const double mu = sim.config().maneuver.mu;
  const double rw = sim.config().vehicle.wheel_radius_m;
  PerWheel<double> fy_prev{};
  double max_slip_error = 0.0;
  double max_slip = 0.0;
  int violations = 0;
  int non_finite = 0;
  int stiffness_updates = 0;
  double stiffness_rel_error_max = 0.0;
  sim.run([&](const StepRecord& r) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      // Eq. 24 recomputed here from the record (loads of this step, lateral forces of the previous one).
      const double arg = kFrictionMargin * mu * mu * r.fz_n[w] * r.fz_n[w] - fy_prev[w] * fy_prev[w];
      const double limit = std::min(540.0, rw * std::sqrt(std::max(arg, 0.0)));
      if (std::abs(r.torque_planned_nm[w]) > limit + 1e-6) {
        ++violations;
      }
      if (r.torque_planned_nm[w] > strategy.command_max_nm()[w] + kTorqueTolNm ||
          r.torque_planned_nm[w] < strategy.command_min_nm()[w] - kTorqueTolNm) {
        ++violations;
      }
      non_finite += std::isfinite(r.torque_planned_nm[w]) ? 0 : 1;
      fy_prev[w] = r.fy_n[w];
      // Eq. 6 estimate against the plant's own slip (after the filters settled).
      const SlipWheelEstimate& e = strategy.slip_estimate().wheel[w];
      if (r.t_s > 0.1) {
        max_slip_error = std::max(max_slip_error, std::abs(e.slip - r.kappa[w]));
        max_slip = std::max(max_slip, std::abs(r.kappa[w]));
      }
      if (e.updated) {
        ++stiffness_updates;
        const double truth = tire.longitudinal_stiffness_n(r.fz_n[w]);
        stiffness_rel_error_max = std::max(stiffness_rel_error_max, std::abs(e.stiffness_n - truth) / truth);
      }
    }
  });
  EXPECT_EQ(violations, 0);
  EXPECT_EQ(non_finite, 0);
  // The plant's slip is computed at the start of the step from the same speeds: the estimate matches it to a small
  // fraction of the largest slip of the run.
  EXPECT_LT(max_slip_error, 0.05 * max_slip + 1e-5) << "max slip " << max_slip;
  RecordProperty("stiffness_updates", stiffness_updates);
  std::printf("%s: max |kappa| %.2e, max |kappa_est - kappa| %.2e, RLS updates %d, max stiffness error %.3f\n",
              GetParam(), max_slip, max_slip_error, stiffness_updates, stiffness_rel_error_max);
  if (stiffness_updates > 0) {
    EXPECT_LT(stiffness_rel_error_max, 0.3);  // measured 0.23 on both roads
  }
  const auto diag = strategy.diagnostics();
  for (const auto& [k, v] : diag) {
    if (k == "friction_circle_violations") {
      EXPECT_EQ(v, 0.0);
    }
  }
  EXPECT_EQ(sim.ledger().solved_steps(), 800U);  // one C/GMRES update per 10 ms over 8 s
}

INSTANTIATE_TEST_SUITE_P(Seed001, MpcaOnLaneChange, ::testing::Values("lanechange-80-high-mu", "lanechange-80-low-mu"));

TEST(MpcaSlipStrategy, CgmresStaysCloseToTheIpoptReferenceStepByStep) {
  Simulation sim(config("lanechange-80-low-mu", "mpca-slip-shadow"));
  sim.run({});
  double gap_max = -1.0;
  double failures = -1.0;
  for (const auto& [k, v] : sim.strategy().diagnostics()) {
    if (k == "gap_max_nm") gap_max = v;
    if (k == "reference_failures") failures = v;
  }
  EXPECT_GE(gap_max, 0.0);
  EXPECT_LT(gap_max, 0.05);  // N m, on torques of tens of N m
  EXPECT_EQ(failures, 0.0);
}

TEST(MpcaSlipStrategy, ShrinkingAndVanishingFeasibleSetReinitialisesAndNeverEmitsNan) {
  const VehicleParams v = vehicle_b();
  MpcaSlipStrategy s(StrategyContext{v, 1e-3}, MpcaSlipStrategy::Mode::kCgmres);
  AllocationInput in = cruise_input(v, 0.85, 2000.0, 300.0, 800.0);
  std::uint32_t seen = 0;
  std::uint64_t step = 0;
  for (; step < 200; ++step) {
    in.step = step;
    in.t_s = 1e-3 * static_cast<double>(step);
    const AllocationOutput o = s.allocate(in);
    ASSERT_TRUE(finite_output(o));
    seen |= o.status;
  }
  EXPECT_EQ(seen & alloc_status::kReinitialised, 0U);
  // mu drops: the box of eq. 24 shrinks past the warm start.
  in.mu = 0.3;
  for (int i = 0; i < 200; ++i, ++step) {
    in.step = step;
    in.t_s = 1e-3 * static_cast<double>(step);
    const AllocationOutput o = s.allocate(in);
    ASSERT_TRUE(finite_output(o));
    for (std::size_t w = 0; w < kWheels; ++w) {
      EXPECT_LE(o.commands[w].torque_nm, s.command_max_nm()[w] + kTorqueTolNm);
      EXPECT_GE(o.commands[w].torque_nm, s.command_min_nm()[w] - kTorqueTolNm);
    }
    seen |= o.status;
  }
  EXPECT_NE(seen & (alloc_status::kReinitialised | alloc_status::kSaturated), 0U);
  // The lateral forces use up the whole circle: the limits cross zero, nothing can be allocated.
  in.fy_n = in.fz_n;
  for (int i = 0; i < 50; ++i, ++step) {
    in.step = step;
    in.t_s = 1e-3 * static_cast<double>(step);
    const AllocationOutput o = s.allocate(in);
    ASSERT_TRUE(finite_output(o));
    EXPECT_NE(o.status & alloc_status::kSaturated, 0U);
    for (std::size_t w = 0; w < kWheels; ++w) {
      EXPECT_NEAR(o.commands[w].torque_nm, 0.0, kTorqueTolNm);
    }
  }
  // Back to a healthy road: the optimisation resumes from a fresh (re-initialised) start.
  in = cruise_input(v, 0.85, 500.0, 300.0, 200.0);
  std::uint32_t after = 0;
  for (int i = 0; i < 100; ++i, ++step) {
    in.step = step;
    in.t_s = 1e-3 * static_cast<double>(step);
    const AllocationOutput o = s.allocate(in);
    ASSERT_TRUE(finite_output(o));
    after |= o.status;
    if (i > 20) {
      EXPECT_EQ(o.status & alloc_status::kSaturated, 0U);
      EXPECT_NEAR(o.fx_unallocated_n, 0.0, 1e-6);
      EXPECT_NEAR(o.mz_unallocated_nm, 0.0, 1e-6);
    }
  }
  EXPECT_NE(after & alloc_status::kReinitialised, 0U);
}

TEST(MpcaSlipStrategy, StandstillAndLowSpeedFallBackCleanly) {
  const VehicleParams v = vehicle_b();
  MpcaSlipStrategy s(StrategyContext{v, 1e-3}, MpcaSlipStrategy::Mode::kCgmres);
  AllocationInput in = cruise_input(v, 0.85, 0.0, 500.0, 100.0);
  in.vx_m_s = 0.0;
  for (auto& w : in.wheels) w.omega_rad_s = 0.0;
  const AllocationOutput o = s.allocate(in);
  EXPECT_TRUE(finite_output(o));
  EXPECT_NE(o.status & alloc_status::kLowSpeedFallback, 0U);
  EXPECT_FALSE(o.solved);
  EXPECT_NEAR(o.fx_unallocated_n, 0.0, 1e-6);  // the static split still meets a feasible demand
  in.vx_m_s = 1.0;
  for (auto& w : in.wheels) w.omega_rad_s = 1.0 / v.wheel_radius_m;
  in.step = 1;
  const AllocationOutput o2 = s.allocate(in);
  EXPECT_TRUE(finite_output(o2));
  EXPECT_NE(o2.status & alloc_status::kLowSpeedFallback, 0U);
}

TEST(MpcaSlipStrategy, RunsTheMpcWhereTheForwardEulerSlipPredictionWouldDiverge) {
  const VehicleParams v = vehicle_b();
  MpcaSlipStrategy s(StrategyContext{v, 1e-3}, MpcaSlipStrategy::Mode::kCgmres);
  AllocationInput in = cruise_input(v, 0.85, 0.0, 300.0, 100.0);
  // 20 km/h: w = 18 rad/s, r_w C_x dtau / (J w) = 0.308 * 50e3 * 0.01 / (2.5 * 18) = 3.4 > 2: forward Euler would
  // diverge, the exponential step of eq. 9 does not.
  in.vx_m_s = 20.0 / 3.6;
  for (auto& w : in.wheels) w.omega_rad_s = in.vx_m_s / v.wheel_radius_m * 1.001;
  int solved = 0;
  for (std::uint64_t k = 0; k < 50; ++k) {
    in.step = k;
    in.t_s = 1e-3 * static_cast<double>(k);
    const AllocationOutput o = s.allocate(in);
    ASSERT_TRUE(finite_output(o));
    EXPECT_EQ(o.status & alloc_status::kLowSpeedFallback, 0U);
    EXPECT_NEAR(o.fx_unallocated_n, 0.0, 1e-6);
    EXPECT_NEAR(o.mz_unallocated_nm, 0.0, 1e-6);
    solved += o.solved ? 1 : 0;
    if (o.solved) {
      EXPECT_EQ(s.last_sample().cgmres_status, CgmresStatus::kOk);
    }
  }
  EXPECT_EQ(solved, 5);
  // Near standstill (1.5 m/s) the slip ratio is ill-defined: the static split.
  in.vx_m_s = 1.5;
  for (auto& w : in.wheels) w.omega_rad_s = in.vx_m_s / v.wheel_radius_m * 1.001;
  in.step = 50;
  EXPECT_NE(s.allocate(in).status & alloc_status::kLowSpeedFallback, 0U);
}

// Vehicle A (J = 1 kg m^2: the slip relaxation rate is 2.5 times vehicle B's) in town: 20 km/h, up to 30 km/h, a
// lane change, down to 12 km/h. Wheel speeds 11-28 rad/s, where r_w C_x dtau / (J w) is 5-14.
Maneuver town_lane_change() {
  Maneuver m;
  m.name = "town-lanechange";
  m.default_vehicle = "vehicle-a";
  m.duration_s = 10.0;
  m.initial_speed_m_s = 20.0 / 3.6;
  m.mu = 0.85;
  m.speed_m_s =
      PiecewiseLinear({0.0, 1.0, 4.0, 6.0, 9.0}, {20.0 / 3.6, 20.0 / 3.6, 30.0 / 3.6, 30.0 / 3.6, 12.0 / 3.6});
  m.path = LanePath::single(m.speed_m_s.integral(0.0, 3.0), 30.0, 3.5);
  m.preview_time_s = 0.8;
  m.upper_controller = UpperController::kLqrDyc;
  return m;
}

SimConfig town_config(const std::string& strategy) {
  SimConfig c;
  c.maneuver = town_lane_change();
  c.vehicle = vehicle_preset("vehicle-a");
  c.vehicle_source = "vehicle-a";
  c.strategy = strategy;
  return c;
}

double diagnostic(const AllocationStrategy& s, const std::string& key) {
  for (const auto& [k, v] : s.diagnostics()) {
    if (k == key) return v;
  }
  return std::nan("");
}

TEST(MpcaSlipStrategy, RunsTheMpcAtTownSpeedsInsideTheFrictionCircle) {
  Simulation sim(town_config("mpca-slip"));
  const auto& strategy = dynamic_cast<const MpcaSlipStrategy&>(sim.strategy());
  const double mu = sim.config().maneuver.mu;
  const double rw = sim.config().vehicle.wheel_radius_m;
  PerWheel<double> fy_prev{};
  int violations = 0;
  int non_finite = 0;
  int fallback_steps = 0;
  int not_ok = 0;
  double min_omega = HUGE_VAL;
  double max_omega = 0.0;
  double max_y = 0.0;
  sim.run([&](const StepRecord& r) {
    for (std::size_t w = 0; w < kWheels; ++w) {
      const double arg = kFrictionMargin * mu * mu * r.fz_n[w] * r.fz_n[w] - fy_prev[w] * fy_prev[w];
      const double limit = std::min(540.0, rw * std::sqrt(std::max(arg, 0.0)));
      if (std::abs(r.torque_planned_nm[w]) > limit + 1e-6) ++violations;
      if (r.torque_planned_nm[w] > strategy.command_max_nm()[w] + kTorqueTolNm ||
          r.torque_planned_nm[w] < strategy.command_min_nm()[w] - kTorqueTolNm) {
        ++violations;
      }
      non_finite += std::isfinite(r.torque_planned_nm[w]) && std::isfinite(r.kappa[w]) ? 0 : 1;
      fy_prev[w] = r.fy_n[w];
      min_omega = std::min(min_omega, r.omega_rad_s[w]);
      max_omega = std::max(max_omega, r.omega_rad_s[w]);
    }
    fallback_steps += (r.alloc_status & alloc_status::kLowSpeedFallback) != 0U ? 1 : 0;
    // Samples at the friction or drive limit (a collapsed eq. 27 box) are not optimised (docs/results-seed001.md).
    if (strategy.last_sample().sampled && !strategy.last_sample().box_collapsed &&
        strategy.last_sample().cgmres_status != CgmresStatus::kOk) {
      ++not_ok;
    }
    max_y = std::max(max_y, r.y_m);
  });
  std::printf("town lane change: w %.1f-%.1f rad/s, y_max %.2f m\n", min_omega, max_omega, max_y);
  EXPECT_LT(min_omega, 12.0);
  EXPECT_GT(max_omega, 25.0);
  EXPECT_EQ(fallback_steps, 0);
  EXPECT_EQ(diagnostic(strategy, "low_speed_steps"), 0.0);
  EXPECT_EQ(diagnostic(strategy, "mpc_samples"), 1000.0);
  EXPECT_EQ(diagnostic(strategy, "friction_circle_violations"), 0.0);
  EXPECT_EQ(not_ok, 0);
  EXPECT_EQ(violations, 0);
  EXPECT_EQ(non_finite, 0);
  EXPECT_NEAR(max_y, 3.5, 0.3);
}

TEST(MpcaSlipStrategy, CgmresStaysCloseToTheIpoptReferenceAtTownSpeeds) {
  // Ipopt solves the same discrete problem (the exponential prediction step): C/GMRES's step gap stays small.
  Simulation sim(town_config("mpca-slip-shadow"));
  sim.run({});
  std::printf("town lane change, shadow: gap max %.3g N m, mean %.3g N m\n", diagnostic(sim.strategy(), "gap_max_nm"),
              diagnostic(sim.strategy(), "gap_mean_nm"));
  EXPECT_EQ(diagnostic(sim.strategy(), "low_speed_steps"), 0.0);
  EXPECT_EQ(diagnostic(sim.strategy(), "reference_failures"), 0.0);
  // N m on torques of 20-100 N m (measured 0.09 max, 0.002 mean; 2e-4 max at 80 km/h, where the slip cost l_1
  // weighs more against the torque-change cost l_2).
  EXPECT_LT(diagnostic(sim.strategy(), "gap_max_nm"), 0.2);
  EXPECT_LT(diagnostic(sim.strategy(), "gap_mean_nm"), 0.01);
}

TEST(MpcaSlipStrategy, NonFiniteInputHoldsTheLastSafeCommand) {
  const VehicleParams v = vehicle_b();
  MpcaSlipStrategy s(StrategyContext{v, 1e-3}, MpcaSlipStrategy::Mode::kCgmres);
  AllocationInput in = cruise_input(v, 0.85, 500.0, 300.0, 200.0);
  const AllocationOutput good = s.allocate(in);
  in.step = 1;
  in.fy_n[2] = std::nan("");
  const AllocationOutput held = s.allocate(in);
  EXPECT_EQ(held.status, alloc_status::kInputRejected);
  for (std::size_t w = 0; w < kWheels; ++w) {
    EXPECT_EQ(held.commands[w].torque_nm, good.commands[w].torque_nm);
  }
}

TEST(MpcaSlipStrategy, AllocatesNothingOnTheHeapAfterSetup) {
  const VehicleParams v = vehicle_b();
  MpcaSlipStrategy s(StrategyContext{v, 1e-3}, MpcaSlipStrategy::Mode::kCgmres);
  AllocationInput in = cruise_input(v, 0.85, 1500.0, 300.0, 600.0);
  (void)s.allocate(in);
  const std::size_t before = ::ev4wd::testing::allocation_count();
  int solved = 0;
  for (std::uint64_t k = 1; k < 2000; ++k) {
    in.step = k;
    in.t_s = 1e-3 * static_cast<double>(k);
    in.mz_demand_nm = 600.0 * std::sin(in.t_s * 3.0);
    in.mu = k > 1000 ? 0.3 : 0.85;  // includes re-initialisations
    solved += s.allocate(in).solved ? 1 : 0;
  }
  EXPECT_EQ(::ev4wd::testing::allocation_count(), before);
  EXPECT_EQ(solved, 199);  // samples at steps 10, 20, ..., 1990
}

TEST(MpcaSlipStrategy, RefusesUnknownOptionsAndBadWeights) {
  StrategyContext ctx{vehicle_b(), 1e-3, {}};
  ctx.options["mpca.horizon"] = 6.0;  // Np is a compile-time constant of the solver
  EXPECT_THROW(MpcaSlipStrategy(ctx, MpcaSlipStrategy::Mode::kCgmres), std::invalid_argument);
  ctx.options = {{"mpca.r_scale", 0.0}};
  EXPECT_THROW(MpcaSlipStrategy(ctx, MpcaSlipStrategy::Mode::kCgmres), std::invalid_argument);
  ctx.options = {{"mpca.kmax", 4.0}, {"mpca.r_scale", 0.5}};
  EXPECT_NO_THROW(MpcaSlipStrategy(ctx, MpcaSlipStrategy::Mode::kCgmres));
}

TEST(TwuoStrategy, MeetsAFeasibleDemandFavouringTheLoadedAxleWithinTheBox) {
  const VehicleParams v = vehicle_b();
  TwuoStrategy s(StrategyContext{v, 1e-3});
  const AllocationInput in = cruise_input(v, 0.85, 0.0, 1000.0, 300.0);
  const AllocationOutput o = s.allocate(in);
  ASSERT_TRUE(finite_output(o));
  EXPECT_TRUE(o.solved);
  EXPECT_LT(std::abs(o.fx_unallocated_n), 0.01 * 1000.0);
  EXPECT_LT(std::abs(o.mz_unallocated_nm), 0.01 * 300.0);
  // Omega = diag(1 / (r mu Fz)^2): with a zero yaw moment the torques would go as Fz^2; the front is heavier.
  EXPECT_GT(o.commands[0].torque_nm + o.commands[1].torque_nm, o.commands[2].torque_nm + o.commands[3].torque_nm);
  // Demand beyond the circle: clamped, the rest reported.
  AllocationInput big = cruise_input(v, 0.2, 0.0, 20000.0, 0.0);
  const AllocationOutput ob = s.allocate(big);
  ASSERT_TRUE(finite_output(ob));
  EXPECT_GT(ob.fx_unallocated_n, 1000.0);
  for (std::size_t w = 0; w < kWheels; ++w) {
    const double lim = v.wheel_radius_m * std::sqrt(kFrictionMargin) * 0.2 * big.fz_n[w];
    EXPECT_LE(std::abs(ob.commands[w].torque_nm), lim + 1e-6);
  }
}

TEST(Summary, ReportsTireSlipEnergyAndWorkloadUsageForEveryStrategy) {
  for (const char* strategy : {"even", "twuo", "mpca-slip"}) {
    Simulation sim(config("lanechange-80-high-mu", strategy));
    sim.run({});
    SummaryMeta meta{"lanechange-80-high-mu", strategy, "vehicle-b", "", 1e-3, 1.0};
    const nlohmann::json j = make_summary(meta, sim.ledger());
    const auto& e = j["tire_slip_energy_j"];
    EXPECT_GT(e["lateral"].get<double>(), 0.0) << strategy;
    EXPECT_GT(e["longitudinal"].get<double>(), 0.0) << strategy;
    EXPECT_NEAR(e["total"].get<double>(), e["lateral"].get<double>() + e["longitudinal"].get<double>(), 1e-9);
    EXPECT_NEAR(e["total"].get<double>(),
                1e3 * (j["losses_kj"]["tire_slip_long"].get<double>() + j["losses_kj"]["tire_slip_lat"].get<double>()),
                1e-6);
    const auto& wl = j["tire_workload_usage"];
    EXPECT_GT(wl["mean"].get<double>(), 0.0);
    EXPECT_GE(wl["max"].get<double>(), wl["mean"].get<double>());
    EXPECT_LT(wl["max"].get<double>(), 1.0);
    EXPECT_GT(wl["variance"].get<double>(), 0.0);
  }
}

}  // namespace
}  // namespace ev4wd

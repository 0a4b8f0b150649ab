// The incremental MPC step (mpc.incremental: kept maps, structured Hessian, kept factor; mpc.warm_active_set: the
// previous QP's active set) against the reference path that rebuilds everything and shifts the active set: the same
// QP to rounding and the same answer to the solver's tolerance, step by step over closed-loop inputs; and the QP time
// budget answered by the existing fallback rules.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "alloc/mpc_motor.hpp"
#include "alloc/mpc_total.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"

namespace ev4wd {
namespace {

/// Every step's input of mpc-motor (vehicle-a) on the WLTC's hardest stretch (saturated braking and acceleration), then
/// a standstill (the speeds bitwise constant: every map kept) with a demand of `standstill_fx_n` from its 150th step,
/// and a lost wheel and its return.
std::vector<AllocationInput> inputs(const VehicleParams& v, double standstill_fx_n) {
  std::vector<AllocationInput> r;
  SimConfig cfg;
  cfg.maneuver = drive_cycle_window(load_maneuver("wltc-class3b"), 1535.0, 1538.0);
  cfg.vehicle = v;
  cfg.strategy = "mpc-motor";
  Simulation sim(cfg);
  while (!sim.finished()) {
    (void)sim.step();
    r.push_back(sim.last_allocation_input());
  }
  AllocationInput still = r.back();
  still.vx_m_s = 0.0;
  for (std::size_t j = 0; j < kWheels; ++j) {
    still.wheels[j].omega_rad_s = 0.0;
    still.wheels[j].i_d_a = 0.0;
    still.wheels[j].i_q_a = 0.0;
  }
  for (int k = 0; k < 300; ++k) {
    still.fx_demand_n = k < 150 ? 0.0 : standstill_fx_n;
    still.demand_saturated = false;
    still.wheels[2].alive = k < 200 || k >= 260;
    r.push_back(still);
  }
  return r;
}

double max_abs_difference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

double bound_difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double d = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (std::isinf(a(i)) || std::isinf(b(i))) {
      if (a(i) != b(i)) return std::numeric_limits<double>::infinity();
    } else {
      d = std::max(d, std::abs(a(i) - b(i)));
    }
  }
  return d;
}

std::unique_ptr<MpcMotorStrategy> make(bool total, const VehicleParams& v, bool reference) {
  StrategyContext ctx{v, 1e-3};
  if (reference) {
    ctx.options["mpc.incremental"] = 0;
    ctx.options["mpc.warm_active_set"] = 0;
  }
  if (total) {
    return std::make_unique<MpcTotalStrategy>(ctx);
  }
  return std::make_unique<MpcMotorStrategy>(ctx);
}

void expect_same_steps(bool total) {
  const VehicleParams v = total ? vehicle_a_inv() : vehicle_a();
  // mpc-total's standstill is held without a demand: with one, replayed open loop (the measured currents stay zero
  // while the plan asks for current), its answers from the two warm starts drift apart by 1e-7 relative and more,
  // step after step, through the linearisation at the previous plan.
  const std::vector<AllocationInput> in = inputs(vehicle_a(), total ? 0.0 : 800.0);
  std::unique_ptr<MpcMotorStrategy> ref = make(total, v, true);
  std::unique_ptr<MpcMotorStrategy> inc = make(total, v, false);
  inc->set_profiling(true);
  std::size_t kept = 0;
  std::size_t reused_factor = 0;
  std::size_t saturated = 0;
  for (std::size_t k = 0; k < in.size(); ++k) {
    SCOPED_TRACE(::testing::Message() << "step " << k);
    const AllocationOutput a = ref->allocate(in[k]);
    const AllocationOutput b = inc->allocate(in[k]);
    const qp::Problem& pa = ref->last_problem();
    const qp::Problem& pb = inc->last_problem();
    // mpc-total's terms are linearised at the previous plan (its rho), which the two paths found from different warm
    // starts, equal to the solver's tolerance only: its cost agrees to that.
    const double tol = total ? 1e-9 : 1e-12;
    ASSERT_LE(max_abs_difference(pa.h, pb.h), tol * (1.0 + pa.h.cwiseAbs().maxCoeff()));
    ASSERT_LE(max_abs_difference(pa.f, pb.f), tol * (1.0 + pa.f.cwiseAbs().maxCoeff()));
    ASSERT_LE(max_abs_difference(pa.a, pb.a), 1e-12 * (1.0 + pa.a.cwiseAbs().maxCoeff()));
    ASSERT_LE(bound_difference(pa.l, pb.l), 1e-9);
    ASSERT_LE(bound_difference(pa.u, pb.u), 1e-9);
    ASSERT_LE(bound_difference(pa.lb, pb.lb), 0.0);
    ASSERT_LE(bound_difference(pa.ub, pb.ub), 0.0);
    // The same answer: the strictly convex QP's unique optimum, found from another warm start (to 1e-7 relative:
    // mpc-total's standstill QPs, priced at the floor amplitude rho_min, move by 2e-8 with their linearisation).
    ASSERT_EQ(a.status, b.status);
    const qp::Info& ib = inc->solver().info();
    ASSERT_EQ(ib.status, qp::Status::kSolved);
    ASSERT_LE(ib.max_violation, 1e-7);
    for (std::size_t j = 0; j < kWheels; ++j) {
      ASSERT_EQ(a.commands[j].mode, b.commands[j].mode);
      ASSERT_NEAR(a.commands[j].u_d_v, b.commands[j].u_d_v, 1e-7 * (1.0 + std::abs(a.commands[j].u_d_v)));
      ASSERT_NEAR(a.commands[j].u_q_v, b.commands[j].u_q_v, 1e-7 * (1.0 + std::abs(a.commands[j].u_q_v)));
      ASSERT_NEAR(a.torque_planned_nm[j], b.torque_planned_nm[j], 1e-7 * (1.0 + std::abs(a.torque_planned_nm[j])));
      ASSERT_EQ(a.saturated[j], b.saturated[j]);
    }
    ASSERT_NEAR(a.fx_unallocated_n, b.fx_unallocated_n, 1e-6);
    ASSERT_NEAR(a.mz_unallocated_nm, b.mz_unallocated_nm, 1e-6);
    kept += inc->profile().maps_reused ? 1U : 0U;
    reused_factor += ib.factorisation_reused ? 1U : 0U;
    const bool limited = std::any_of(b.saturated.begin(), b.saturated.end(), [](bool x) { return x; });
    saturated += (b.status & alloc_status::kSaturated) != 0 || limited ? 1U : 0U;
  }
  // The run exercised what it is meant to: saturation (a wheel at a limit), kept maps, and (mpc-motor, whose Hessian is
  // then unchanged) a kept factor.
  EXPECT_GT(saturated, 50U);
  EXPECT_GT(kept, 250U);
  if (!total) {
    EXPECT_GT(reused_factor, 250U);
  }
}

TEST(MpcStep, IncrementalMpcMotorStepGivesTheReferenceAnswer) {
  expect_same_steps(false);
}

TEST(MpcStep, IncrementalMpcTotalStepGivesTheReferenceAnswer) {
  expect_same_steps(true);
}

TEST(MpcStep, ASpentTimeBudgetIsAnsweredByTheFallbackRulesAndCounted) {
  // A budget of a nanosecond: every solve ends with kTimeLimit before its first active-set change, so no plan is ever
  // found and there is none to shift: every step is seed 000's static split (kFallback; the shifted-plan rule is
  // AQpOutOfIterationsIsAnsweredByThePreviousPlanWhenItStillMeetsEveryConstraint's). Never a NaN, every step
  // counted.
  StrategyContext ctx{vehicle_a(), 1e-3};
  ctx.options["mpc.qp_time_budget_us"] = 1e-3;
  MpcMotorStrategy s(ctx);
  const std::vector<AllocationInput> in = inputs(vehicle_a(), 800.0);
  std::size_t fallback = 0;
  const std::size_t steps = 400;
  for (std::size_t k = 0; k < steps; ++k) {
    const AllocationOutput out = s.allocate(in[k]);
    fallback += (out.status & alloc_status::kFallback) != 0 ? 1U : 0U;

    for (std::size_t j = 0; j < kWheels; ++j) {
      ASSERT_TRUE(std::isfinite(out.torque_planned_nm[j]));
      ASSERT_TRUE(std::isfinite(out.commands[j].u_d_v) && std::isfinite(out.commands[j].u_q_v));
    }
  }
  EXPECT_EQ(fallback, steps);
  double limits = -1.0;
  double shifted = -1.0;
  double statics = -1.0;
  for (const auto& [key, value] : s.diagnostics()) {
    if (key == "qp_time_limits") limits = value;
    if (key == "shifted_plans_applied") shifted = value;
    if (key == "static_fallbacks") statics = value;
  }
  EXPECT_EQ(limits, static_cast<double>(steps));
  EXPECT_EQ(shifted, 0.0);
  EXPECT_EQ(statics, static_cast<double>(fallback));
}

TEST(MpcStep, StepOptionsAreValidated) {
  for (const auto& [key, value] : {std::pair{"mpc.warm_active_set", 2.0}, std::pair{"mpc.qp_time_budget_us", -1.0}}) {
    StrategyContext ctx{vehicle_a(), 1e-3};
    ctx.options[key] = value;
    EXPECT_THROW(MpcMotorStrategy{ctx}, std::invalid_argument) << key;
  }
}

}  // namespace
}  // namespace ev4wd

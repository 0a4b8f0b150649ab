// mpc-total (alloc/mpc_total.hpp): the added cost's gradient and Hessian in the QP against finite differences of
// the same cost evaluated directly; the friction circle; never worse than mpc-motor where the objectives coincide
// up to the tire term; options; QP dumps.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include <Eigen/Eigenvalues>
#include <string>

#include "alloc/mpc_motor.hpp"
#include "alloc/mpc_total.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"
#include "solver/qp_recorder.hpp"

namespace ev4wd {
namespace {

AllocationInput cruise(const VehicleParams& v, double speed, double fx_n, double mz_nm) {
  AllocationInput in;
  in.fx_demand_n = fx_n;
  in.mz_demand_nm = mz_nm;
  in.vx_m_s = speed;
  for (std::size_t j = 0; j < kWheels; ++j) {
    // a little slip on each wheel, different per wheel, and some current already flowing
    in.wheels[j].omega_rad_s = speed * (1.0 + 0.002 * static_cast<double>(j + 1)) / v.wheel_radius_m;
    in.wheels[j].limits = PmsmCircuit(v.drives[j].motor, v.drives[j].inverter).torque_limits(in.wheels[j].omega_rad_s);
    in.wheels[j].i_d_a = -1.5 - 0.5 * static_cast<double>(j);
    in.wheels[j].i_q_a = 12.0 + 4.0 * static_cast<double>(j);
    in.fz_n[j] = v.static_load_n(j) * (1.0 + 0.05 * static_cast<double>(j));
  }
  return in;
}

TEST(MpcTotal, AddedCostGradientAndHessianMatchFiniteDifferences) {
  const VehicleParams v = vehicle_a_inv();
  const StrategyContext ctx{v, 1e-3};
  MpcTotalStrategy total(ctx);
  MpcMotorStrategy motor(ctx);
  const AllocationInput in = cruise(v, 13.9, 500.0, 150.0);
  for (int call = 0; call < 2; ++call) {
    // The second call linearises the inverter term at the first call's plan, shifted.
    (void)total.allocate(in);
    (void)motor.allocate(in);
    // Same prediction and same eq. 15 terms: what mpc-total adds is the difference of the two QPs' costs.
    const Eigen::MatrixXd dh = total.last_problem().h - motor.last_problem().h;
    const Eigen::VectorXd df = total.last_problem().f - motor.last_problem().f;
    const Eigen::Index n = dh.rows();
    std::mt19937 rng(7 + call);
    std::uniform_real_distribution<double> uni(-60.0, 60.0);
    Eigen::VectorXd u(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      u(i) = uni(rng);
    }
    const double step = 1e-2;  // V; the cost is quadratic, so central differences are exact up to roundoff
    Eigen::VectorXd grad_fd(n);
    Eigen::MatrixXd hess_fd(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::VectorXd up = u;
      Eigen::VectorXd um = u;
      up(i) += step;
      um(i) -= step;
      grad_fd(i) = (total.added_cost(up, in) - total.added_cost(um, in)) / (2.0 * step);
      for (Eigen::Index k = 0; k < n; ++k) {
        Eigen::VectorXd upp = up;
        Eigen::VectorXd upm = up;
        Eigen::VectorXd ump = um;
        Eigen::VectorXd umm = um;
        upp(k) += step;
        upm(k) -= step;
        ump(k) += step;
        umm(k) -= step;
        hess_fd(i, k) = (total.added_cost(upp, in) - total.added_cost(upm, in) - total.added_cost(ump, in) +
                         total.added_cost(umm, in)) /
                        (4.0 * step * step);
      }
    }
    if (call == 0) {
      // First call: no warm start, both strategies' input-rate terms equal, so the linear term is comparable too.
      const Eigen::VectorXd grad_qp = dh * u + df;
      EXPECT_LT((grad_qp - grad_fd).norm(), 1e-6 * grad_fd.norm()) << "call " << call;
    }
    EXPECT_LT((dh - hess_fd).norm(), 1e-5 * dh.norm()) << "call " << call;
    EXPECT_GT(dh.norm(), 0.0);
    // The added Hessian is positive semidefinite (a convex cost).
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (dh + dh.transpose()));
    EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-9 * eig.eigenvalues().maxCoeff()) << "call " << call;
  }
  // The majoriser's amplitudes are the previous plan's mean currents (floored), not the defaults.
  bool some_above_floor = false;
  for (const double r : total.rho()) {
    some_above_floor = some_above_floor || r > 2.0 * total.total_params().rho_min_a;
  }
  EXPECT_TRUE(some_above_floor);
}

TEST(MpcTotal, PlannedTorquesStayInsideTheFrictionCircle) {
  const VehicleParams v = vehicle_a_inv();
  MpcTotalStrategy total(StrategyContext{v, 1e-3});
  AllocationInput in = cruise(v, 20.0, 1200.0, 0.0);
  in.mu = 0.12;  // with |Fy| = 0.08 Fz the circle leaves 50-75 N m per wheel, below the drives' 100 N m
  for (std::size_t j = 0; j < kWheels; ++j) {
    in.fy_n[j] = 0.08 * in.fz_n[j];
  }
  AllocationOutput out;
  for (int k = 0; k < 20; ++k) {
    out = total.allocate(in);
  }
  for (std::size_t j = 0; j < kWheels; ++j) {
    const double fz = in.fz_n[j];
    const double cap = v.wheel_radius_m * std::sqrt(0.85 * in.mu * in.mu * fz * fz - in.fy_n[j] * in.fy_n[j]);
    EXPECT_LE(std::abs(out.torque_planned_nm[j]), cap + 1e-6) << j;
    EXPECT_GT(std::abs(out.torque_planned_nm[j]), 0.8 * cap) << j;  // the demand asks for more than friction gives
  }
  EXPECT_GT(out.fx_unallocated_n, 100.0);
  EXPECT_TRUE(out.status & alloc_status::kSaturated);  // beyond the friction box: cut (Mz first) and flagged
  // mpc-motor has no friction circle: it plans past it.
  MpcMotorStrategy motor(StrategyContext{v, 1e-3});
  for (int k = 0; k < 20; ++k) {
    out = motor.allocate(in);
  }
  double most = 0.0;
  for (std::size_t j = 0; j < kWheels; ++j) {
    most = std::max(most, std::abs(out.torque_planned_nm[j]));
  }
  EXPECT_GT(most,
            v.wheel_radius_m * std::sqrt(0.85 * in.mu * in.mu * in.fz_n[0] * in.fz_n[0] - in.fy_n[0] * in.fy_n[0]));
}

TEST(MpcTotal, NeverWorseThanMpcMotorOnANedcSegmentWithoutInverterLosses) {
  // vehicle-a: lossless inverters, so the two objectives differ only by the tire term (and the friction circle,
  // never active on the NEDC). 60 s: the first ECE-15 hill (accelerations, cruise, braking).
  auto run = [](const std::string& strategy) {
    SimConfig c;
    c.maneuver = load_maneuver("nedc");
    c.maneuver.duration_s = 60.0;
    c.vehicle = vehicle_a();
    c.vehicle_source = "vehicle-a";
    c.strategy = strategy;
    Simulation sim(c);
    sim.run({});
    return std::make_pair(sim.ledger().energy(), sim.ledger().tracking());
  };
  const auto [em, tm] = run("mpc-motor");
  const auto [et, tt] = run("mpc-total");
  EXPECT_EQ(et.inverter_j, 0.0);
  EXPECT_LE(et.in_j, em.in_j);
  EXPECT_LE(et.slip_long_j, em.slip_long_j);
  EXPECT_LE(tt.sse_vx_m2_s2, 1.05 * tm.sse_vx_m2_s2);
  EXPECT_LT(et.balance_rel_error(), 1e-4);
}

TEST(MpcTotal, AtStandstillWithoutDemandNoCurrentFlows) {
  // Standing still with zero demand the battery power is least with every current zero (seen once: a steady
  // d-axis current on one wheel, 7 W for nothing, from a wrong linear term).
  const VehicleParams v = vehicle_a_inv();
  MpcTotalStrategy total(StrategyContext{v, 1e-3});
  AllocationInput in = cruise(v, 0.0, 0.0, 0.0);
  for (std::size_t j = 0; j < kWheels; ++j) {
    in.wheels[j].omega_rad_s = 0.0;
    in.wheels[j].i_d_a = 0.0;
    in.wheels[j].i_q_a = 0.0;
  }
  AllocationOutput out;
  for (int k = 0; k < 200; ++k) {
    out = total.allocate(in);
  }
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_NEAR(out.commands[j].u_d_v, 0.0, 1e-3) << j;
    EXPECT_NEAR(out.commands[j].u_q_v, 0.0, 1e-3) << j;
  }
}

TEST(MpcTotal, StandingAfterABrakingDrawsNoPower) {
  // NEDC with vehicle-a-inv: the first stop (28-49 s). Priced on the mean current over each step, the inverter term
  // once let the front currents flip sign every step (+-2.9 A, a mean of zero) and the car drew 7 W per front wheel
  // standing still; priced on the currents at the step ends, nothing flows: each drive draws its inverter's
  // switching loss at zero current alone (the switching energies' offsets, model/inverter_loss.hpp).
  SimConfig c;
  c.maneuver = load_maneuver("nedc");
  c.maneuver.duration_s = 40.0;
  c.vehicle = vehicle_a_inv();
  c.vehicle_source = "vehicle-a-inv";
  c.strategy = "mpc-total";
  Simulation sim(c);
  double most_w = 0.0;
  double most_a = 0.0;
  int standing = 0;
  sim.run([&](const StepRecord& r) {
    if (r.t_s >= 32.0 && r.t_s < 40.0) {
      ++standing;
      for (std::size_t w = 0; w < kWheels; ++w) {
        const InverterParams& inv = c.vehicle.drives[w].inverter;
        const double idle_w = inverter_loss_coefficients(inv.losses, inv.vdc_v).k0_w;
        most_w = std::max(most_w, std::abs(r.p_in_w[w] - idle_w));
        most_a = std::max(most_a, std::hypot(r.i_d_a[w], r.i_q_a[w]));
      }
    }
  });
  EXPECT_EQ(standing, 8000);
  EXPECT_LT(most_w, 0.5);
  EXPECT_LT(most_a, 0.05);
}

TEST(MpcTotal, OptionsAreValidatedAndQpsCanBeDumped) {
  StrategyContext ctx{vehicle_a_inv(), 1e-3};
  ctx.options["total.rho_min_a"] = 0.0;
  EXPECT_THROW(MpcTotalStrategy{ctx}, std::invalid_argument);
  ctx.options.clear();
  ctx.options["mpca.horizon"] = 5.0;
  try {
    MpcTotalStrategy s(ctx);
    FAIL() << "unknown key accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mpc-total"), std::string::npos) << e.what();
  }
  ctx.options.clear();
  ctx.options["mpc.horizon"] = 4.0;
  ctx.options["total.tire_slip"] = 0.0;
  const std::string path =
      (std::filesystem::temp_directory_path() / ("ev4wd-mpc-total-qps-" + std::to_string(::getpid()) + ".txt"))
          .string();
  {
    MpcTotalStrategy s(ctx);
    EXPECT_EQ(s.params().horizon, 4);
    EXPECT_TRUE(s.params().friction_circle);
    EXPECT_FALSE(s.total_params().tire_slip);
    s.record_qps(path);
    const AllocationInput in = cruise(ctx.vehicle, 13.9, 400.0, 0.0);
    for (int k = 0; k < 3; ++k) {
      (void)s.allocate(in);
    }
  }
  qp::QpReader reader(path);
  qp::QpRecord rec;
  int records = 0;
  while (reader.next(&rec)) {
    EXPECT_EQ(rec.problem.h.rows(), 32);
    ++records;
  }
  std::filesystem::remove(path);
  EXPECT_EQ(records, 3);
}

}  // namespace
}  // namespace ev4wd

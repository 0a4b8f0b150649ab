// The loss-minimising allocation at one operating point: model consistency, derivatives, physics of the optimum.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "optref/allocation_problem.hpp"
#include "optref/allocation_solver.hpp"
#include "optref/vehicle_setup.hpp"
#include "params/presets.hpp"

namespace ev4wd::optref {
namespace {

constexpr double kSpeed50kmh_m_s = 50.0 / 3.6;
// Motor set A: kt = 1.5 * 8 * 0.12 = 1.44 N m / A, 70 A -> 100.8 N m per wheel; four wheels / R = 1353 N.
constexpr double kTorqueRatedNm = 1.5 * 8 * 0.12 * 70.0;
constexpr double kWheelRadiusM = 0.298;  // vehicle A
constexpr double kFxCapacityN = 4.0 * kTorqueRatedNm / kWheelRadiusM;

VehicleSetup identical_motors() {
  ev4wd::VehicleParams p = ev4wd::vehicle_a();
  p.drives[2].inverter.series_r_ohm = 0.0;
  p.drives[3].inverter.series_r_ohm = 0.0;
  return vehicle_setup(p);
}
VehicleSetup rear_series() {
  return vehicle_setup(ev4wd::vehicle_a());
}

/// Equal split with i_dt = 0: the baseline any allocator should beat.
double equal_split_power_w(const AllocationProblem& p) {
  return total_power_w(p, equal_split_currents(p));
}

TEST(MotorSteadyState, AffineMapsReproduceTheCircuitExactly) {
  DriveParams d;
  d.motor.lq_h = 1.3e-3;  // salient, to exercise the bilinear torque
  d.inverter.series_r_ohm = 0.12;
  const PmsmCircuit c(d.motor, d.inverter);
  const double omega_m = 80.0;
  const MotorSteadyState m = MotorSteadyState::at(c, omega_m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> cur(-60.0, 60.0);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector2d x(cur(rng), cur(rng));
    const PmsmOperatingPoint op = c.steady_state(x(0), x(1), omega_m);
    EXPECT_NEAR(m.power_w(x), op.p_in_w, 1e-9 * (1.0 + std::abs(op.p_in_w)));
    EXPECT_NEAR(m.torque_nm(x), op.torque_nm, 1e-12 * (1.0 + std::abs(op.torque_nm)));
    EXPECT_NEAR(m.current(x)(0), op.i_d_a, 1e-10);
    EXPECT_NEAR(m.current(x)(1), op.i_q_a, 1e-10);
    EXPECT_NEAR(m.voltage(x)(0), op.u_d_v, 1e-9);
    EXPECT_NEAR(m.voltage(x)(1), op.u_q_v, 1e-9);
  }
}

TEST(AllocationSolver, DerivativeCheckerFindsNoErrors) {
  VehicleSetup v = rear_series();
  for (DriveParams& d : v.drives) {
    d.motor.lq_h = 1.3e-3;  // Ld != Lq: non-zero torque Hessian
  }
  const AllocationProblem p = make_problem(v, Demand{kSpeed50kmh_m_s, 600.0, 250.0});
  Currents x0;
  x0 << -5.0, 20.0, -3.0, 35.0, -8.0, 10.0, -1.0, 30.0;  // away from the optimum, all blocks non-trivial
  AllocationSolver solver;
  const DerivativeCheckReport r = solver.check_derivatives(p, x0);
  EXPECT_TRUE(r.ran) << r.output;
  EXPECT_EQ(r.errors, 0) << r.output;
}

TEST(AllocationSolver, IdenticalMotorsAndNoYawMomentSplitEqually) {
  AllocationSolver solver;
  for (const double speed : {2.0, kSpeed50kmh_m_s, 33.0}) {
    for (const double fx : {-900.0, 150.0, 800.0}) {
      const AllocationSolution s = solver.solve(make_problem(identical_motors(), Demand{speed, fx, 0.0}));
      ASSERT_EQ(s.status, SolveStatus::optimal) << speed << " " << fx;
      const double t_each = fx * kWheelRadiusM / 4.0;
      for (std::size_t j = 0; j < kWheels; ++j) {
        EXPECT_NEAR(s.torque_nm[j], t_each, 1e-5 * std::abs(t_each) + 1e-6) << "wheel " << j;
        EXPECT_NEAR(s.i_dt_a[j], s.i_dt_a[0], 1e-6);
      }
    }
  }
}

TEST(AllocationSolver, SeriesResistorOnTheRearPairShiftsTorqueForward) {
  AllocationSolver solver;
  for (const double fx : {300.0, 800.0, -600.0}) {
    const AllocationSolution s = solver.solve(make_problem(rear_series(), Demand{kSpeed50kmh_m_s, fx, 0.0}));
    ASSERT_EQ(s.status, SolveStatus::optimal);
    for (const std::size_t rear : {2u, 3u}) {
      EXPECT_LT(std::abs(s.torque_nm[rear]), std::abs(s.torque_nm[rear - 2]) - 1.0) << "fx " << fx;
    }
    EXPECT_NEAR(s.unallocated_fx_n, 0.0, 1e-6);
    EXPECT_NEAR(s.unallocated_mz_nm, 0.0, 1e-6);
  }
}

TEST(AllocationSolver, OptimumNeverCostsMoreThanTheEqualSplit) {
  AllocationSolver solver;
  for (const VehicleSetup& v : {identical_motors(), rear_series()}) {
    for (const double speed : {1.0, kSpeed50kmh_m_s, 30.0}) {
      for (const double fx : {-800.0, 0.0, 400.0, 800.0}) {  // with Mz 300: right pair 179 N m of 201.6
        for (const double mz : {0.0, 300.0}) {
          const AllocationProblem p = make_problem(v, Demand{speed, fx, mz});
          const AllocationSolution s = solver.solve(p);
          ASSERT_TRUE(is_solved(s.status));
          EXPECT_LE(s.power_w, equal_split_power_w(p) + 1e-6);
          EXPECT_LE(s.max_current_ratio, 1.0 + 1e-6);
          EXPECT_LE(s.max_voltage_ratio, 1.0 + 1e-6);
        }
      }
    }
  }
  // With the lossy rear pair the gain is strict and sizeable at a moderate demand.
  const AllocationProblem p = make_problem(rear_series(), Demand{kSpeed50kmh_m_s, 800.0, 0.0});
  EXPECT_LT(solver.solve(p).power_w, equal_split_power_w(p) - 10.0);
}

void expect_finite(const AllocationSolution& s) {
  EXPECT_TRUE(std::isfinite(s.power_w));
  EXPECT_TRUE(std::isfinite(s.unallocated_fx_n));
  EXPECT_TRUE(std::isfinite(s.unallocated_mz_nm));
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_TRUE(std::isfinite(s.torque_nm[j]) && std::isfinite(s.i_dt_a[j]) && std::isfinite(s.i_qt_a[j]));
  }
}

TEST(AllocationSolver, DemandBeyondTheCurrentLimitIsInfeasible) {
  AllocationSolver solver;
  const AllocationProblem p = make_problem(identical_motors(), Demand{kSpeed50kmh_m_s, 1.2 * kFxCapacityN, 0.0});
  EXPECT_TRUE(demand_exceeds_torque_capacity(p));
  const AllocationSolution s = solver.solve(p);
  EXPECT_EQ(s.status, SolveStatus::infeasible);
  EXPECT_EQ(s.ipopt_status, kIpoptNotRun);
  EXPECT_GT(s.unallocated_fx_n, 0.1 * kFxCapacityN);
  expect_finite(s);
}

TEST(AllocationSolver, IpoptItselfReportsInfeasibility) {
  // Past the certificate: a yaw moment that needs more than the right pair's current, found by Ipopt once the
  // certificate is out of play (Ld != Lq disables it).
  VehicleSetup v = identical_motors();
  for (DriveParams& d : v.drives) {
    d.motor.lq_h = 1.0001e-3;
  }
  AllocationSolver solver;
  const AllocationProblem p = make_problem(v, Demand{kSpeed50kmh_m_s, 0.0, 1500.0});
  EXPECT_FALSE(demand_exceeds_torque_capacity(p));
  const AllocationSolution s = solver.solve(p);
  EXPECT_EQ(s.status, SolveStatus::infeasible) << s.ipopt_status;
  EXPECT_EQ(s.ipopt_status, 2);  // Ipopt::Infeasible_Problem_Detected
  expect_finite(s);
  EXPECT_GT(std::abs(s.unallocated_mz_nm), 100.0);
}

// At 33 m/s, w_e = 8 * 33 / 0.298 = 886 rad/s and the back-EMF w_e psi_f is 106 V.
constexpr double kHighSpeed_m_s = 33.0;

TEST(AllocationSolver, LowBusForcesFieldWeakening) {
  VehicleSetup v = identical_motors();
  for (DriveParams& d : v.drives) {
    d.inverter.vdc_v = 100.0;  // 57.7 V circle: needs psi_f + Ld i_dt <= 0.065 Wb, i.e. i_dt <= about -55 A
  }
  AllocationSolver solver;
  const AllocationSolution s = solver.solve(make_problem(v, Demand{kHighSpeed_m_s, 200.0, 0.0}));
  ASSERT_EQ(s.status, SolveStatus::optimal);
  EXPECT_NEAR(s.max_voltage_ratio, 1.0, 1e-6);  // on the voltage circle
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_LT(s.i_dt_a[j], -50.0);
  }
}

TEST(AllocationSolver, BackEmfBeyondFieldWeakeningIsInfeasible) {
  VehicleSetup v = identical_motors();
  for (DriveParams& d : v.drives) {
    d.inverter.vdc_v = 60.0;  // 34.6 V circle: would need i_dt <= -81 A, beyond the 70 A limit
  }
  AllocationSolver solver;
  const AllocationProblem p = make_problem(v, Demand{kHighSpeed_m_s, 200.0, 0.0});
  EXPECT_FALSE(demand_exceeds_torque_capacity(p));  // the voltage limit makes it infeasible: Ipopt's finding
  const AllocationSolution s = solver.solve(p);
  EXPECT_EQ(s.status, SolveStatus::infeasible) << s.ipopt_status;
  expect_finite(s);
}

// Motor set B (vehicle-b) at 100 km/h: w_m = 27.78 / 0.308 = 90.2 rad/s, so the 30 kW limit allows 332.6 N m per
// wheel, well below the current limit (540 N m less the iron-loss current) and the voltage circle (|u| / u_max about
// 0.7 there); four wheels at the power limit give 4320 N.
constexpr double kSpeed100kmh_m_s = 100.0 / 3.6;
constexpr double kPowerMaxW = 30000.0;
constexpr double kVehicleBRadiusM = 0.308;
constexpr double kOmega100kmh = kSpeed100kmh_m_s / kVehicleBRadiusM;
constexpr double kFxPowerCapacityN = 4.0 * kPowerMaxW / kOmega100kmh / kVehicleBRadiusM;

VehicleSetup vehicle_b_setup() {
  return vehicle_setup(ev4wd::vehicle_b());
}
VehicleSetup without_power_limit(VehicleSetup v) {
  for (DriveParams& d : v.drives) {
    d.motor.power_max_w = 0.0;
  }
  return v;
}

TEST(MotorSteadyState, PowerRatioDerivativesMatchCentralDifferences) {
  DriveParams d = ev4wd::vehicle_b().drives[0];
  d.motor.lq_h = 0.8e-3;  // salient: the power ratio is bilinear, with a non-zero Hessian
  const MotorSteadyState m = MotorSteadyState::at(PmsmCircuit(d.motor, d.inverter), kOmega100kmh);
  ASSERT_TRUE(m.has_power_limit());
  EXPECT_DOUBLE_EQ(m.power_limited_torque_nm(), kPowerMaxW / kOmega100kmh);
  const Eigen::Vector2d x(-30.0, 140.0);
  // The ratio is the model's mechanical power over the limit.
  EXPECT_NEAR(m.power_ratio(x) * kPowerMaxW,
              PmsmCircuit(d.motor, d.inverter).steady_state(x(0), x(1), kOmega100kmh).p_mech_w, 1e-9);
  const double h = 1e-3;  // the ratio is a quadratic: central differences are exact up to roundoff
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d e = Eigen::Vector2d::Unit(k) * h;
    const double fd = (m.power_ratio(x + e) - m.power_ratio(x - e)) / (2.0 * h);
    EXPECT_NEAR(m.power_ratio_gradient(x)(k), fd, 1e-9);
    const Eigen::Vector2d hd = (m.power_ratio_gradient(x + e) - m.power_ratio_gradient(x - e)) / (2.0 * h);
    EXPECT_NEAR(m.power_ratio_hessian()(0, k), hd(0), 1e-12);
    EXPECT_NEAR(m.power_ratio_hessian()(1, k), hd(1), 1e-12);
  }
  EXPECT_NE(m.power_ratio_hessian()(1, 0), 0.0);
  // No limit, or standstill: the ratio and its derivatives vanish.
  DriveParams a;
  const MotorSteadyState none = MotorSteadyState::at(PmsmCircuit(a.motor, a.inverter), kOmega100kmh);
  EXPECT_FALSE(none.has_power_limit());
  EXPECT_EQ(none.power_ratio(x), 0.0);
  EXPECT_FALSE(MotorSteadyState::at(PmsmCircuit(d.motor, d.inverter), 0.0).has_power_limit());
}

TEST(AllocationSolver, DerivativeCheckerCoversThePowerLimit) {
  // Vehicle-b at 100 km/h with a demand at the power limit (every wheel near 30 kW), Ld != Lq and the friction rows
  // on, so every row block, the power rows included, is checked. Ipopt's checker measures errors relative to
  // max(|finite difference|, 1): the 30 kW rows have entries of order w_m kt / P = 0.007 and a Hessian of order
  // w_m kr / P = 1e-5, so the second pass lowers the limit to 300 W to make the power rows' derivatives O(1).
  for (const double p_max : {kPowerMaxW, 300.0}) {
    VehicleSetup v = vehicle_b_setup();
    for (DriveParams& d : v.drives) {
      d.motor.lq_h = 1.5e-3;
      d.motor.power_max_w = p_max;
    }
    const AllocationProblem p = make_problem(v, Demand{kSpeed100kmh_m_s, 0.97 * kFxPowerCapacityN, 400.0});
    ASSERT_TRUE(p.power_limit);
    ASSERT_TRUE(p.friction_limit);
    Currents x0;
    x0 << -20.0, 140.0, -10.0, 150.0, -30.0, 135.0, -5.0, 155.0;  // about 0.92-1.04 x the 30 kW torque
    if (p_max == kPowerMaxW) {
      double worst = 0.0;
      for (std::size_t j = 0; j < kWheels; ++j) {
        worst = std::max(worst, std::abs(p.motors[j].power_ratio(AllocationProblem::motor_x(x0, j))));
      }
      ASSERT_GT(worst, 1.0);  // at the point checked, the power limit matters
    }
    AllocationSolver solver;
    const DerivativeCheckReport r = solver.check_derivatives(p, x0);
    EXPECT_TRUE(r.ran) << r.output;
    EXPECT_EQ(r.errors, 0) << r.output;
  }
}

/// Reference optimum by a 1-D search, independent of Ipopt, for Ld = Lq (T = kt i_qt): the problem separates into
/// the left and the right pair, each with one degree of freedom (the front wheel's torque s; the rear gives the rest),
/// and for a given torque each wheel's loss-minimising i_dt is the stationary point of its power, a quadratic in
/// i_dt (the current and voltage limits are checked to be inactive there). Golden-section search over s within
/// the power-limited torque range (the pair's losses are convex in s).
struct PairOptimum {
  double power_w = 0.0;
  double front_nm = 0.0;
  double rear_nm = 0.0;
  double max_current_ratio = 0.0;
  double max_voltage_ratio = 0.0;
};

double wheel_power_at_torque(const MotorSteadyState& m, double t_nm, double& current_ratio, double& voltage_ratio) {
  Eigen::Vector2d x(0.0, t_nm / m.kt_nm_a);
  x(0) = -m.power_gradient(x)(0) / m.power_hessian()(0, 0);
  current_ratio = std::sqrt(m.current_ratio2(x));
  voltage_ratio = std::sqrt(m.voltage_ratio2(x));
  return m.power_w(x);
}

PairOptimum pair_optimum(const MotorSteadyState& front, const MotorSteadyState& rear, double pair_torque_nm) {
  const double t_max_f = front.power_limited_torque_nm();
  const double t_max_r = rear.power_limited_torque_nm();
  double a = std::max(-t_max_f, pair_torque_nm - t_max_r);
  double b = std::min(t_max_f, pair_torque_nm + t_max_r);
  const auto cost = [&](double s) {
    double ci = 0.0;
    double cu = 0.0;
    return wheel_power_at_torque(front, s, ci, cu) + wheel_power_at_torque(rear, pair_torque_nm - s, ci, cu);
  };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a);
  double d = a + g * (b - a);
  while (b - a > 1e-9) {
    if (cost(c) < cost(d)) {
      b = d;
    } else {
      a = c;
    }
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  PairOptimum o;
  o.front_nm = 0.5 * (a + b);
  o.rear_nm = pair_torque_nm - o.front_nm;
  double ci_f = 0.0;
  double cu_f = 0.0;
  double ci_r = 0.0;
  double cu_r = 0.0;
  o.power_w = wheel_power_at_torque(front, o.front_nm, ci_f, cu_f) + wheel_power_at_torque(rear, o.rear_nm, ci_r, cu_r);
  o.max_current_ratio = std::max(ci_f, ci_r);
  o.max_voltage_ratio = std::max(cu_f, cu_r);
  return o;
}

TEST(AllocationSolver, PowerLimitHoldsAndTheOptimumIsStillOptimal) {
  // Vehicle-b with a series resistor on the rear pair: without the power limit the optimum loads the front motors
  // with 31-35 kW each at 100 km/h, Fx 3600 N and Mz 200 N m (checked first); with it, the front pair sits on 30 kW and
  // the rest goes to the rear, at the least power the 1-D search finds.
  VehicleSetup v = vehicle_b_setup();
  v.drives[2].inverter.series_r_ohm = 0.05;
  v.drives[3].inverter.series_r_ohm = 0.05;
  const Demand demand{kSpeed100kmh_m_s, 3600.0, 200.0};
  AllocationSolver solver;
  const AllocationProblem free_p = make_problem(without_power_limit(v), demand);
  ASSERT_FALSE(free_p.power_limit);
  const AllocationSolution free_s = solver.solve(free_p);
  ASSERT_EQ(free_s.status, SolveStatus::optimal);
  EXPECT_GT(free_s.torque_nm[0] * kOmega100kmh, 1.03 * kPowerMaxW);  // 31.0 kW (left, less loaded)
  EXPECT_GT(free_s.torque_nm[1] * kOmega100kmh, 1.10 * kPowerMaxW);  // 35.4 kW

  const AllocationProblem p = make_problem(v, demand);
  ASSERT_TRUE(p.power_limit);
  ASSERT_FALSE(demand_exceeds_torque_capacity(p));
  const AllocationSolution s = solver.solve(p);
  ASSERT_EQ(s.status, SolveStatus::optimal) << s.ipopt_status;
  EXPECT_NEAR(s.unallocated_fx_n, 0.0, 1e-6);
  EXPECT_NEAR(s.unallocated_mz_nm, 0.0, 1e-6);
  EXPECT_NEAR(s.max_power_ratio, 1.0, 1e-6);  // on the limit, not past it
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_LE(std::abs(s.torque_nm[j] * kOmega100kmh), kPowerMaxW * (1.0 + 1e-6)) << "wheel " << j;
    // The model's own torque range (PmsmCircuit::torque_limits, what the plant enforces) admits it.
    const TorqueLimits lim = PmsmCircuit(v.drives[j].motor, v.drives[j].inverter).torque_limits(kOmega100kmh);
    EXPECT_LE(s.torque_nm[j], lim.max_nm + 1e-3) << "wheel " << j;
  }
  EXPECT_GT(s.power_w, free_s.power_w);  // the limit costs something

  const double left_nm = 0.5 * (p.total_torque_demand_nm() - p.yaw_torque_demand_nm());
  const double right_nm = 0.5 * (p.total_torque_demand_nm() + p.yaw_torque_demand_nm());
  const PairOptimum left = pair_optimum(p.motors[0], p.motors[2], left_nm);
  const PairOptimum right = pair_optimum(p.motors[1], p.motors[3], right_nm);
  for (const PairOptimum* o : {&left, &right}) {
    EXPECT_LT(o->max_current_ratio, 0.95);
    EXPECT_LT(o->max_voltage_ratio, 0.95);
  }
  EXPECT_NEAR(left.front_nm, kPowerMaxW / kOmega100kmh, 1e-6);  // the reference is on the limit too
  EXPECT_NEAR(s.power_w, left.power_w + right.power_w, 1e-3);
  EXPECT_NEAR(s.torque_nm[0], left.front_nm, 1e-3);
  EXPECT_NEAR(s.torque_nm[2], left.rear_nm, 1e-3);
  EXPECT_NEAR(s.torque_nm[1], right.front_nm, 1e-3);
  EXPECT_NEAR(s.torque_nm[3], right.rear_nm, 1e-3);
}

TEST(AllocationSolver, DemandBeyondThePowerLimitIsCertifiedInfeasible) {
  AllocationSolver solver;
  // Fx: all four wheels at 30 kW give 4320 N. Mz at Fx = 0: the right pair delivers R Mz / d, at most
  // 2 x 332.6 N m, so Mz up to 3618 N m.
  const double mz_capacity_nm = 2.0 * kPowerMaxW / kOmega100kmh * vehicle_b_setup().track_m / kVehicleBRadiusM;
  for (const Demand& d : {Demand{kSpeed100kmh_m_s, 1.04 * kFxPowerCapacityN, 0.0},
                          Demand{kSpeed100kmh_m_s, -1.04 * kFxPowerCapacityN, 0.0},
                          Demand{kSpeed100kmh_m_s, 0.0, 1.05 * mz_capacity_nm}}) {
    // Without the limit the demand is met (the motors' current and voltage allow about 535 N m here).
    const AllocationSolution free_s = solver.solve(make_problem(without_power_limit(vehicle_b_setup()), d));
    EXPECT_EQ(free_s.status, SolveStatus::optimal) << d.fx_n << " " << d.mz_nm;
    const AllocationProblem p = make_problem(vehicle_b_setup(), d);
    EXPECT_TRUE(demand_exceeds_torque_capacity(p)) << d.fx_n << " " << d.mz_nm;
    const AllocationSolution s = solver.solve(p);
    EXPECT_EQ(s.status, SolveStatus::infeasible);
    EXPECT_EQ(s.ipopt_status, kIpoptNotRun);
    expect_finite(s);
  }
  // Just inside: left to Ipopt, which meets it with every wheel at most at the limit.
  const AllocationProblem p = make_problem(vehicle_b_setup(), Demand{kSpeed100kmh_m_s, 0.995 * kFxPowerCapacityN, 0.0});
  EXPECT_FALSE(demand_exceeds_torque_capacity(p));
  const AllocationSolution s = solver.solve(p);
  ASSERT_EQ(s.status, SolveStatus::optimal) << s.ipopt_status;
  EXPECT_LE(s.max_power_ratio, 1.0 + 1e-6);
  EXPECT_NEAR(s.unallocated_fx_n, 0.0, 1e-6);
  // Ld != Lq: the current disk is out of the certificate, the power limit still certifies.
  VehicleSetup salient = vehicle_b_setup();
  for (DriveParams& dr : salient.drives) {
    dr.motor.lq_h = 0.6e-3;
  }
  EXPECT_TRUE(
      demand_exceeds_torque_capacity(make_problem(salient, Demand{kSpeed100kmh_m_s, 1.04 * kFxPowerCapacityN, 0.0})));
  EXPECT_FALSE(demand_exceeds_torque_capacity(
      make_problem(without_power_limit(salient), Demand{kSpeed100kmh_m_s, 1.04 * kFxPowerCapacityN, 0.0})));
}

TEST(AllocationSolver, PowerRowsOnlyWhereALimitApplies) {
  EXPECT_FALSE(make_problem(rear_series(), Demand{kSpeed50kmh_m_s, 500.0, 0.0}).power_limit);  // motor set A
  EXPECT_FALSE(make_problem(vehicle_b_setup(), Demand{0.0, 500.0, 0.0}).power_limit);          // standstill
  EXPECT_TRUE(make_problem(vehicle_b_setup(), Demand{1.0, 500.0, 0.0}).power_limit);
  // One limited motor is enough; the others keep free rows. Alternating structures on one solver (the TNLP is
  // rebuilt when the rows change) give the same numbers as fresh solvers.
  VehicleSetup one = without_power_limit(vehicle_b_setup());
  one.drives[1].motor.power_max_w = kPowerMaxW;
  const Demand d{kSpeed100kmh_m_s, 3000.0, 1500.0};  // without a limit FR would carry about 33 kW
  AllocationSolver shared;
  const AllocationSolution a1 = shared.solve(make_problem(one, d));
  const AllocationSolution b1 = shared.solve(make_problem(without_power_limit(one), d));
  const AllocationSolution a2 = shared.solve(make_problem(one, d));
  ASSERT_EQ(a1.status, SolveStatus::optimal);
  ASSERT_EQ(b1.status, SolveStatus::optimal);
  EXPECT_GT(b1.torque_nm[1] * kOmega100kmh, 1.05 * kPowerMaxW);
  EXPECT_NEAR(a1.torque_nm[1] * kOmega100kmh, kPowerMaxW, 1e-6 * kPowerMaxW);
  EXPECT_GT(a1.torque_nm[3] * kOmega100kmh, kPowerMaxW);  // RR has no limit here
  AllocationSolver fresh_a;
  AllocationSolver fresh_b;
  EXPECT_EQ(a1.power_w, fresh_a.solve(make_problem(one, d)).power_w);
  EXPECT_EQ(a2.power_w, a1.power_w);
  EXPECT_EQ(b1.power_w, fresh_b.solve(make_problem(without_power_limit(one), d)).power_w);
}

TEST(AllocationSolver, VehicleAResultsAreUnchangedByThePowerLimit) {
  // Motor set A has no power limit, so its NLP has no power rows: the optimum of the docs' example point, as the
  // solver gave it before the power rows existed (17 significant digits), is reproduced to 1e-12.
  const AllocationProblem p = make_problem(rear_series(), Demand{13.9, 500.0, 300.0});
  ASSERT_FALSE(p.power_limit);
  AllocationSolver solver;
  const AllocationSolution s = solver.solve(p);
  ASSERT_EQ(s.status, SolveStatus::optimal);
  EXPECT_EQ(s.iterations, 7);
  const auto near = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::abs(b); };
  EXPECT_PRED2(near, s.power_w, 8318.028389278314);
  const std::array<double, kWheels> t{9.785041239242497, 90.01792631395512, 4.309553355352109, 44.88747909145028};
  const std::array<double, kWheels> id{-2.736033649923482, -2.7360336497861746, -1.3870767990787474,
                                       -1.3870767990775097};
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_PRED2(near, s.torque_nm[j], t[j]) << "wheel " << j;
    EXPECT_PRED2(near, s.i_dt_a[j], id[j]) << "wheel " << j;
  }
  EXPECT_EQ(s.max_power_ratio, 0.0);
}

TEST(MakeProblem, RefusesBadData) {
  VehicleSetup v = identical_motors();
  v.wheel_radius_m = 0.0;
  EXPECT_THROW((void)make_problem(v, Demand{10.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW((void)make_problem(identical_motors(), Demand{-1.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW((void)make_problem(identical_motors(), Demand{1.0, std::nan(""), 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace ev4wd::optref

namespace ev4wd::optref {
namespace {

TEST(TotalLoss, ObjectiveDerivativesMatchCentralDifferences) {
  // vehicle-a-inv's power stage, tire slip on, salient motor (non-zero torque Hessian), accelerating.
  VehicleSetup v = vehicle_setup(ev4wd::vehicle_a_inv());
  v.tire_slip = true;
  for (DriveParams& d : v.drives) {
    d.motor.lq_h = 1.3e-3;
  }
  Demand dem{kSpeed50kmh_m_s, 600.0, 250.0};
  dem.accel_m_s2 = 1.2;
  const AllocationProblem p = make_problem(v, dem);
  const MotorSteadyState& m = p.motors[0];
  ASSERT_TRUE(m.has_inverter_loss);
  ASSERT_GT(m.slip_coefficient, 0.0);
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(-3.0, 25.0), Eigen::Vector2d(1.0, -40.0)}) {
    // The objective is the circuit's input power plus the closed-form inverter loss plus the slip power.
    const PmsmOperatingPoint op =
        PmsmCircuit(v.drives[0].motor, v.drives[0].inverter).steady_state(x(0), x(1), p.omega_m_rad_s);
    const double tire_torque = op.torque_nm - v.wheel_inertia_kg_m2 * dem.accel_m_s2 / v.wheel_radius_m -
                               v.rolling_coefficient * v.fz_n[0] * v.wheel_radius_m;
    const double slip =
        std::pow(tire_torque / v.wheel_radius_m, 2) * dem.speed_m_s / (v.slip_stiffness_per_n * v.fz_n[0]);
    // The coefficient form leaves out SVPWM's zero-sequence term (model/inverter_loss.hpp), bounded.
    const double zs = m.inverter.zero_sequence_bound_w(m.current(x).norm());
    EXPECT_NEAR(m.total_power_w(x), op.p_in_w + op.p_inverter_w + slip, 0.01 + zs);  // 0.01 W: |i| smoothing
    EXPECT_NEAR(m.power_w(x), op.p_in_w, 1e-6);
    EXPECT_NEAR(m.inverter_loss_w(x), op.p_inverter_w, 1e-6 + zs);
    EXPECT_NEAR(m.slip_power_w(x), slip, 1e-6);
    const double h = 1e-4;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d e = Eigen::Vector2d::Unit(k) * h;
      const double fd = (m.total_power_w(x + e) - m.total_power_w(x - e)) / (2.0 * h);
      EXPECT_NEAR(m.total_power_gradient(x)(k), fd, 1e-5 * (1.0 + std::abs(fd)));
      const Eigen::Vector2d hd = (m.total_power_gradient(x + e) - m.total_power_gradient(x - e)) / (2.0 * h);
      EXPECT_NEAR(m.total_power_hessian(x)(0, k), hd(0), 1e-5 * (1.0 + std::abs(hd(0))));
      EXPECT_NEAR(m.total_power_hessian(x)(1, k), hd(1), 1e-5 * (1.0 + std::abs(hd(1))));
    }
  }
  // Ipopt's checker on the whole problem.
  Currents x0;
  x0 << -5.0, 20.0, -3.0, 35.0, -8.0, 10.0, -1.0, 30.0;
  AllocationSolver solver;
  const DerivativeCheckReport r = solver.check_derivatives(p, x0);
  EXPECT_TRUE(r.ran) << r.output;
  EXPECT_EQ(r.errors, 0) << r.output;
}

TEST(TotalLoss, LosslessProblemsAreUnchangedAndLossesCostEnergy) {
  // Without inverter losses and tire slip the objective is the motor input power, bit for bit.
  const AllocationProblem a = make_problem(rear_series(), Demand{kSpeed50kmh_m_s, 500.0, 300.0});
  const Eigen::Vector2d x(-2.0, 30.0);
  for (const MotorSteadyState& m : a.motors) {
    EXPECT_EQ(m.total_power_w(x), m.power_w(x));
    EXPECT_EQ(m.total_power_gradient(x), m.power_gradient(x));
    EXPECT_EQ(m.total_power_hessian(x), m.power_hessian());
  }
  AllocationSolver solver;
  const AllocationSolution s0 = solver.solve(a);
  VehicleSetup inv = vehicle_setup(ev4wd::vehicle_a_inv());
  const AllocationSolution s1 = solver.solve(make_problem(inv, Demand{kSpeed50kmh_m_s, 500.0, 300.0}));
  inv.tire_slip = true;
  const AllocationSolution s2 = solver.solve(make_problem(inv, Demand{kSpeed50kmh_m_s, 500.0, 300.0}));
  ASSERT_TRUE(is_solved(s0.status) && is_solved(s1.status) && is_solved(s2.status));
  EXPECT_EQ(s0.inverter_w, 0.0);
  EXPECT_GT(s1.inverter_w, 100.0);
  EXPECT_GT(s1.power_w, s0.power_w + s1.inverter_w - 5.0);  // the optimum cannot avoid the inverter's losses
  EXPECT_GT(s2.slip_w, 0.0);
  EXPECT_NEAR(s2.power_w, s1.power_w + s2.slip_w, 1.0);
}

}  // namespace
}  // namespace ev4wd::optref

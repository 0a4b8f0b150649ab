// The loss-minimising allocation at one operating point: model consistency, derivatives, physics of the optimum.
#include <gtest/gtest.h>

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
  EXPECT_TRUE(demand_exceeds_current_capacity(p));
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
  EXPECT_FALSE(demand_exceeds_current_capacity(p));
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
  EXPECT_FALSE(demand_exceeds_current_capacity(p));  // the voltage limit makes it infeasible: Ipopt's finding
  const AllocationSolution s = solver.solve(p);
  EXPECT_EQ(s.status, SolveStatus::infeasible) << s.ipopt_status;
  expect_finite(s);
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

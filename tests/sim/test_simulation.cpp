// The whole single-process system: energy balance over the NEDC, tracking, the lane change, summary contract.
#include <gtest/gtest.h>
#include <matio.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"
#include "sim/summary.hpp"
#include "sim/trace.hpp"

namespace ev4wd {
namespace {

SimConfig config(const std::string& scenario, const std::string& strategy) {
  SimConfig c;
  c.maneuver = load_maneuver(scenario);
  c.vehicle = vehicle_preset(c.maneuver.default_vehicle);
  c.vehicle_source = c.maneuver.default_vehicle;
  c.strategy = strategy;
  return c;
}

TEST(Simulation, NedcWholeVehicleEnergyBalanceClosesAndSpeedIsTracked) {
  Simulation sim(config("nedc", "even"));
  double distance = 0.0;
  sim.run([&](const StepRecord& r) { distance += r.vx_m_s * 1e-3; });
  const EnergyTotals& e = sim.ledger().energy();
  // Electrical energy = kinetic change + copper + series + iron + tire slip + drag + rolling (+ magnetic change).
  EXPECT_LT(e.balance_rel_error(), 0.005);
  EXPECT_GT(e.in_j, 0.0);
  EXPECT_LT(e.in_negative_j, 0.0);  // regeneration happened
  EXPECT_LT(sim.ledger().tracking().max_abs_vx_kmh, 2.0);
  EXPECT_NEAR(distance, 1014.6, 0.01 * 1014.6);
  // Rolling resistance work is f_r m g times the distance.
  EXPECT_NEAR(e.rolling_j, 0.010 * 1110.0 * 9.80665 * distance, 0.01 * e.rolling_j);
  EXPECT_EQ(sim.ledger().steps(), 195000U);
}

TEST(Simulation, LaneChangeIsDrivenAndTheYawRateFollowsTheReference) {
  Simulation sim(config("accel-lanechange-decel", "even"));
  double max_steer = 0.0;
  sim.run([&](const StepRecord& r) { max_steer = std::max(max_steer, std::abs(r.steer_rad)); });
  EXPECT_NEAR(sim.vehicle_state().y_m, 3.5, 0.15);
  EXPECT_GT(max_steer, 0.01);
  EXPECT_LT(sim.ledger().tracking().max_abs_vx_kmh, 1.0);
  EXPECT_LT(sim.ledger().tracking().max_abs_yaw_rate_rad_s, 0.05);
  EXPECT_LT(sim.ledger().energy().balance_rel_error(), 0.005);
}

TEST(Simulation, LowMuLaneChangeStaysStable) {
  Simulation sim(config("lanechange-80-low-mu", "even"));
  sim.run({});
  EXPECT_NEAR(sim.vehicle_state().y_m, 3.5, 0.3);
  EXPECT_LT(std::abs(sim.vehicle_state().yaw_rad), 0.05);
}

TEST(Simulation, DoubleLaneChangeIsDrivenThroughTheCourseWithinFriction) {
  for (const std::string name : {"dlc-80-high-mu", "dlc-80-low-mu"}) {
    SimConfig c = config(name, "even");
    const double mu = c.maneuver.mu;
    const double x0 = 2.0 * 80.0 / 3.6;  // course entry
    Simulation sim(c);
    double y3_min = 1e9;
    double y3_max = -1e9;
    double y5_max = -1e9;
    double ay_max = 0.0;
    sim.run([&](const StepRecord& r) {
      if (r.x_m >= x0 + 45.0 && r.x_m <= x0 + 70.0) {  // section 3: the offset lane
        y3_min = std::min(y3_min, r.y_m);
        y3_max = std::max(y3_max, r.y_m);
      }
      if (r.x_m >= x0 + 95.0 && r.x_m <= x0 + 110.0) {  // section 5: back in the first lane
        y5_max = std::max(y5_max, r.y_m);
      }
      ay_max = std::max(ay_max, std::abs(r.vx_m_s * r.yaw_rate_rad_s));
    });
    EXPECT_GT(y3_min, 2.9) << name;
    // Within section 3's cone lane for the centre of gravity (3.5 +- 0.31 m for vehicle-b's footprint; the
    // footprint itself: tests/sim/test_dlc_gates.cpp).
    EXPECT_LT(y3_max, 3.8) << name;
    EXPECT_LT(y5_max, 0.9) << name;
    EXPECT_LT(std::abs(sim.vehicle_state().y_m), 0.1) << name;
    EXPECT_LT(std::abs(sim.vehicle_state().yaw_rad), 0.02) << name;
    // The steady-state lateral acceleration vx r can not exceed what the road gives (mu g).
    EXPECT_LT(ay_max, mu * 9.80665) << name;
    EXPECT_GT(ay_max, 3.0) << name << ": a harder maneuver than the single lane change";
    EXPECT_LT(sim.ledger().energy().balance_rel_error(), 0.005) << name;
  }
}

TEST(Simulation, EnergyBalanceClosesWithInverterLosses) {
  // vehicle-a-inv: the drives draw the inverter's losses from the bus too; the ledger books them and still closes
  // as tightly as without them.
  SimConfig lossless = config("accel-lanechange-decel", "static-qp");
  SimConfig inv = lossless;
  inv.vehicle = vehicle_a_inv();
  inv.vehicle_source = "vehicle-a-inv";
  Simulation a(lossless);
  a.run({});
  Simulation b(inv);
  b.run({});
  const EnergyTotals& ea = a.ledger().energy();
  const EnergyTotals& eb = b.ledger().energy();
  EXPECT_EQ(ea.inverter_j, 0.0);
  EXPECT_GT(eb.inverter_j, 0.02 * eb.in_positive_j);
  EXPECT_GT(eb.in_j, ea.in_j + 0.5 * eb.inverter_j);
  EXPECT_LT(eb.balance_rel_error(), 1e-4);
  EXPECT_LT(eb.balance_rel_error(), 2.0 * ea.balance_rel_error() + 1e-6);
}

TEST(Summary, CarriesEveryContractKey) {
  Simulation sim(config("lanechange-80-high-mu", "even"));
  sim.run({});
  SummaryMeta meta{"lanechange-80-high-mu", "even", "vehicle-b", params_fingerprint(vehicle_b()), 1e-3, 1.0};
  const nlohmann::json j = make_summary(meta, sim.ledger());
  for (const char* k :
       {"scenario", "strategy", "vehicle", "steps", "sim_time_s", "wall_s", "energy_kj", "energy_balance_rel_error"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  for (const char* k : {"copper", "iron", "inverter", "tire_slip_long", "tire_slip_lat"}) {
    EXPECT_TRUE(j["losses_kj"].contains(k)) << k;
  }
  EXPECT_TRUE(j["tracking_sse"].contains("vx"));
  EXPECT_TRUE(j["tracking_sse"].contains("yaw_rate"));
  EXPECT_TRUE(j["tracking_max_abs"].contains("vx_kmh"));
  EXPECT_TRUE(j["tracking_max_abs"].contains("yaw_rate"));
  for (const char* k : {"mean", "p99", "max"}) {
    EXPECT_EQ(j["solve_time_us"][k].get<double>(), 0.0) << k;  // `even` does not solve
  }
  EXPECT_EQ(j["steps"].get<std::uint64_t>(), 8000U);
}

TEST(Trace, CsvAndMatHoldTheSameColumns) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ev4wd-trace-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    Simulation sim(config("lanechange-80-high-mu", "even"));
    TraceWriter w((dir / "trace.csv").string(), (dir / "trace.mat").string(), 100);
    sim.run([&](const StepRecord& r) { w.add(r); });
    w.close();
  }
  std::ifstream csv(dir / "trace.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_s,x_m,", 0), 0U);
  int lines = 0;
  for (std::string l; std::getline(csv, l);) {
    ++lines;
  }
  EXPECT_EQ(lines, 80);
  mat_t* mat = Mat_Open((dir / "trace.mat").string().c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  matvar_t* v = Mat_VarRead(mat, "vx_m_s");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->dims[0], 80U);
  EXPECT_NEAR(static_cast<const double*>(v->data)[0], 80.0 / 3.6, 1e-6);
  Mat_VarFree(v);
  Mat_Close(mat);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ev4wd

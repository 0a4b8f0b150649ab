// Seed 001 at the friction limit: the demand limit (yaw moment first), saturation reported by twuo and mpca-slip,
// mpca-slip stable where its eq. 24/27 box collapses, no opposite-sign splits held by l_2, and the calibrated
// profiles slc-paper-* (docs/results-seed001.md).
#include <gtest/gtest.h>

#include <cmath>

#include "alloc/mpca_slip.hpp"
#include "alloc/twuo.hpp"
#include "cruise_input.hpp"
#include "effectiveness/eq7.hpp"
#include "params/presets.hpp"
#include "sim/simulation.hpp"
#include "sim/summary.hpp"

namespace ev4wd {
namespace {

constexpr double kFrictionMargin = 0.85;  // eta of eq. 24 (Table III)

SimConfig config_of(const Maneuver& m, const std::string& strategy) {
  SimConfig c;
  c.maneuver = m;
  c.vehicle = vehicle_preset(m.default_vehicle);
  c.vehicle_source = m.default_vehicle;
  c.strategy = strategy;
  return c;
}

/// The slc-paper maneuver shape (ramp from start_kmh to 80 km/h over 4 s, then 3.5 m over length_m, preview
/// 0.3 s, LQR upper level, 9 s) at any mu.
Maneuver ramp_lane_change(double mu, double start_kmh, double length_m) {
  Maneuver m = load_maneuver("slc-paper-high-mu");
  m.name = "ramp-lane-change";
  m.mu = mu;
  m.initial_speed_m_s = start_kmh / 3.6;
  m.speed_m_s = PiecewiseLinear({0.0, 4.0}, {start_kmh / 3.6, 80.0 / 3.6});
  m.path = LanePath::single(m.speed_m_s.integral(0.0, 4.0), length_m, 3.5);
  return m;
}

double diagnostic(const AllocationStrategy& s, const std::string& key) {
  for (const auto& [k, v] : s.diagnostics()) {
    if (k == key) return v;
  }
  return std::nan("");
}

/// A steady 80 km/h input (vehicle B, straight road) for direct allocate() calls.
AllocationInput straight_input(const VehicleParams& v, double mu, double fx_n, double mz_nm) {
  return test_inputs::cruise_input(v, mu, 0.0, fx_n, mz_nm);
}

/// Eq. 24's box per wheel for a straight-road input (no lateral force).
PerWheel<double> adhesion_nm(const VehicleParams& v, const AllocationInput& in) {
  PerWheel<double> a{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    a[w] = std::min(540.0, v.wheel_radius_m * std::sqrt(kFrictionMargin) * in.mu * in.fz_n[w]);
  }
  return a;
}

/// Runs `s` for 50 steps (five MPC samples) on `in`; returns the last output.
AllocationOutput settle(AllocationStrategy& s, AllocationInput in) {
  AllocationOutput o;
  for (std::uint64_t step = 0; step < 50; ++step) {
    in.step = step;
    in.t_s = 1e-3 * static_cast<double>(step);
    o = s.allocate(in);
  }
  return o;
}

class Saturation : public ::testing::TestWithParam<const char*> {};

TEST_P(Saturation, DemandBeyondTheWheelsIsFlaggedWithItsUnallocatedPartYawMomentFirst) {
  const VehicleParams v = vehicle_b();
  const StrategyContext ctx{v, 1e-3};
  const std::string name = GetParam();
  auto make = [&]() -> std::unique_ptr<AllocationStrategy> {
    if (name == "twuo") return std::make_unique<TwuoStrategy>(ctx);
    return std::make_unique<MpcaSlipStrategy>(ctx, MpcaSlipStrategy::Mode::kCgmres);
  };
  const WheelEffectiveness eff(v.wheel_radius_m, v.track_m);
  // TWUO's eq. 43 tracks the demand softly (its Omega term): a met demand leaves up to ~1 N / 1 N m.
  const double tol = name == "twuo" ? 1.0 : 1e-6;

  // (a) Force beyond the circle (mu 0.3: about 4.3 kN in all), a yaw moment the wheels can give: the yaw moment
  // is met, the force is what is left, and both are reported.
  {
    auto s = make();
    const AllocationInput in = straight_input(v, 0.3, 8000.0, 800.0);
    const AllocationOutput o = settle(*s, in);
    const PerWheel<double> a = adhesion_nm(v, in);
    for (std::size_t w = 0; w < kWheels; ++w) {
      EXPECT_LE(std::abs(o.torque_planned_nm[w]), a[w] + 1e-9) << name << " wheel " << w;
    }
    const Eigen::Vector2d got = eff.apply(o.torque_planned_nm);
    EXPECT_NE(o.status & alloc_status::kSaturated, 0U) << name;
    EXPECT_NEAR(o.fx_unallocated_n, in.fx_demand_n - got[0], 1e-6) << name;
    EXPECT_NEAR(o.mz_unallocated_nm, in.mz_demand_nm - got[1], 1e-6) << name;
    EXPECT_NEAR(o.mz_unallocated_nm, 0.0, tol) << name << ": the yaw moment comes first";
    // What is left for the force: every wheel at its limit except the side that gives up force for the moment.
    const double k = 2.0 * v.wheel_radius_m / v.track_m;
    const double reachable_tt = a[0] + a[1] + a[2] + a[3] - k * in.mz_demand_nm;
    EXPECT_NEAR(got[0] * v.wheel_radius_m, reachable_tt, name == "twuo" ? 2.0 : 1e-6) << name;
    EXPECT_GT(o.fx_unallocated_n, 3000.0) << name;
  }
  // (b) A yaw moment beyond the wheels (no force): the largest reachable moment, no force traded for it.
  {
    auto s = make();
    const AllocationInput in = straight_input(v, 0.3, 0.0, 5000.0);
    const AllocationOutput o = settle(*s, in);
    const PerWheel<double> a = adhesion_nm(v, in);
    const Eigen::Vector2d got = eff.apply(o.torque_planned_nm);
    const double mz_max = (a[0] + a[1] + a[2] + a[3]) * v.track_m / (2.0 * v.wheel_radius_m);
    EXPECT_NE(o.status & alloc_status::kSaturated, 0U) << name;
    // (TWUO: eq. 43's soft tracking leaves about 0.1 % of it.)
    EXPECT_NEAR(got[1], mz_max, name == "twuo" ? 1e-3 * mz_max : 1e-6) << name;
    EXPECT_NEAR(o.mz_unallocated_nm, in.mz_demand_nm - got[1], 1e-6) << name;
    EXPECT_NEAR(o.fx_unallocated_n, -got[0], 1e-6) << name;
    EXPECT_LT(std::abs(got[0]), name == "twuo" ? 5.0 : 1e-6) << name;
  }
  // (c) A reachable demand: not saturated, nothing unallocated.
  {
    auto s = make();
    const AllocationOutput o = settle(*s, straight_input(v, 0.85, 1500.0, 300.0));
    EXPECT_EQ(o.status & alloc_status::kSaturated, 0U) << name;
    EXPECT_NEAR(o.fx_unallocated_n, 0.0, tol) << name;
    EXPECT_NEAR(o.mz_unallocated_nm, 0.0, tol) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Seed001, Saturation, ::testing::Values("twuo", "mpca-slip"));

struct Stability {
  double max_sideslip_rad = 0.0;
  double final_lane_error_m = 0.0;
  double final_heading_rad = 0.0;
  int violations = 0;
  int non_finite = 0;
  int opposite_unsaturated = 0;  ///< steps with an opposite-sign split (both > 5 N m) on a side, demand met
  int steps = 0;
};

Stability run_checked(Simulation& sim) {
  Stability st;
  const auto* mpca = dynamic_cast<const MpcaSlipStrategy*>(&sim.strategy());
  const double mu = sim.config().maneuver.mu;
  const double rw = sim.config().vehicle.wheel_radius_m;
  PerWheel<double> fy_prev{};
  sim.run([&](const StepRecord& r) {
    ++st.steps;
    st.max_sideslip_rad = std::max(st.max_sideslip_rad, std::abs(std::atan2(r.vy_m_s, std::max(r.vx_m_s, 0.1))));
    bool opposite = false;
    for (std::size_t w = 0; w < kWheels; ++w) {
      // Eq. 24 from the record (loads of this step, lateral forces of the previous one, as the strategy sees).
      const double arg = kFrictionMargin * mu * mu * r.fz_n[w] * r.fz_n[w] - fy_prev[w] * fy_prev[w];
      const double limit = std::min(540.0, rw * std::sqrt(std::max(arg, 0.0)));
      if (std::abs(r.torque_planned_nm[w]) > limit + 1e-6) ++st.violations;
      if (mpca != nullptr && (r.torque_planned_nm[w] > mpca->command_max_nm()[w] + 1e-9 ||
                              r.torque_planned_nm[w] < mpca->command_min_nm()[w] - 1e-9)) {
        ++st.violations;
      }
      st.non_finite += std::isfinite(r.torque_planned_nm[w]) ? 0 : 1;
      fy_prev[w] = r.fy_n[w];
    }
    for (std::size_t j = 0; j < 2; ++j) {
      const double f = r.torque_planned_nm[j];
      const double b = r.torque_planned_nm[j + 2];
      opposite = opposite || (f * b < 0.0 && std::min(std::abs(f), std::abs(b)) > 5.0);
    }
    if (opposite && (r.alloc_status & alloc_status::kSaturated) == 0U) ++st.opposite_unsaturated;
  });
  st.final_lane_error_m = std::abs(sim.vehicle_state().y_m - 3.5);
  st.final_heading_rad = std::abs(sim.vehicle_state().yaw_rad);
  return st;
}

TEST(MpcaSlipAtTheFrictionLimit, CollapsedBoxesKeepTheVehicleStableInsideTheFrictionCircle) {
  // mu 0.45, 62 -> 80 km/h, 3.5 m over 24 m: beyond the road (TWUO too slides, about 14 deg of sideslip), the
  // eq. 27 box collapses for hundreds of samples. Before the yaw-moment-first limit, mpca-slip spun here
  // (sideslip 58 deg, heading -1.1 rad at the end) while TWUO recovered.
  const Maneuver m = ramp_lane_change(0.45, 62.0, 24.0);
  Simulation sim(config_of(m, "mpca-slip"));
  const Stability st = run_checked(sim);
  Simulation ref(config_of(m, "twuo"));
  const Stability tw = run_checked(ref);
  std::printf("mu 0.45, 24 m: sideslip max mpca %.1f deg, twuo %.1f deg; collapsed %.0f, re-init %.0f\n",
              st.max_sideslip_rad * 57.2958, tw.max_sideslip_rad * 57.2958,
              diagnostic(sim.strategy(), "collapsed_boxes"), diagnostic(sim.strategy(), "reinitialisations"));
  EXPECT_GT(diagnostic(sim.strategy(), "collapsed_boxes"), 50.0) << "the case must reach the friction limit";
  EXPECT_EQ(diagnostic(sim.strategy(), "friction_circle_violations"), 0.0);
  EXPECT_EQ(st.violations, 0);
  EXPECT_EQ(st.non_finite, 0);
  // Stable: back in the target lane and straight at the end, sliding no more than TWUO does (+ 2 deg).
  EXPECT_LT(st.final_lane_error_m, 0.3);
  EXPECT_LT(st.final_heading_rad, 0.05);
  EXPECT_LT(st.max_sideslip_rad, tw.max_sideslip_rad + 2.0 / 57.2958);
  EXPECT_LT(sim.ledger().energy().balance_rel_error(), 0.005);
}

TEST(MpcaSlipAtTheFrictionLimit, OppositeSignSplitsAreNotHeldOnceTheDemandIsMetAgain) {
  // mu 0.45, 68 -> 80 km/h, 40.5 m (a neighbour of slc-paper-low-mu): saturated for a few hundred steps. Before
  // the l_2 reference was repaired, the torque-change penalty held front-drive / rear-brake splits for 3209 of
  // the 9000 steps after the demand was met again; eq. 25's follow-up of the demand between samples leaves a
  // few transient ones (87 measured).
  Simulation sim(config_of(ramp_lane_change(0.45, 68.0, 40.5), "mpca-slip"));
  const Stability st = run_checked(sim);
  EXPECT_GT(diagnostic(sim.strategy(), "demand_limited_steps"), 100.0) << "the case must reach the friction limit";
  EXPECT_LT(st.opposite_unsaturated, st.steps / 50) << "opposite-sign split steps, demand met";
  EXPECT_EQ(st.violations, 0);
}

TEST(SlcPaperProfiles, RunCloseTheirEnergyBalanceAndMatchThePapersTwuoSeverity) {
  // Calibrated on TWUO's published figures only (seed 001 Tables IV-VII): total tire slip energy and the mean
  // per-step sum over the wheels of squared workload usage. Paper: 8007.47 J / 0.296 (mu 0.85), 6679.84 J /
  // 0.706 (mu 0.45).
  struct Target {
    const char* name;
    double mu;
    double total_j;
    double sum_sq_mean;
  };
  for (const Target& t :
       {Target{"slc-paper-high-mu", 0.85, 8007.47, 0.2962}, Target{"slc-paper-low-mu", 0.45, 6679.84, 0.7058}}) {
    for (const char* strategy : {"twuo", "mpca-slip"}) {
      Simulation sim(config_of(load_maneuver(t.name), strategy));
      EXPECT_EQ(sim.config().maneuver.mu, t.mu);
      const Stability st = run_checked(sim);
      EXPECT_LT(sim.ledger().energy().balance_rel_error(), 0.005) << t.name << " " << strategy;
      EXPECT_LT(st.final_lane_error_m, 0.1) << t.name << " " << strategy;
      EXPECT_EQ(st.violations, 0) << t.name << " " << strategy;
      if (std::string(strategy) == "twuo") {
        SummaryMeta meta{t.name, strategy, "vehicle-b", "", 1e-3, 1.0};
        const nlohmann::json j = make_summary(meta, sim.ledger());
        // Measured: total +3.3 % / -1.6 %, sum-sq mean +5.0 % / -0.7 % of the paper's (mu 0.85 / 0.45).
        EXPECT_NEAR(j["tire_slip_energy_j"]["total"].get<double>(), t.total_j, 0.05 * t.total_j) << t.name;
        EXPECT_NEAR(j["tire_workload_sum_sq"]["mean"].get<double>(), t.sum_sq_mean, 0.08 * t.sum_sq_mean) << t.name;
        // The per-step sum over four wheels exceeds one wheel's usage, whose maximum is about 1 at the limit.
        EXPECT_GT(j["tire_workload_sum_sq"]["max"].get<double>(), j["tire_workload_usage"]["max"].get<double>());
      }
    }
  }
}

}  // namespace
}  // namespace ev4wd

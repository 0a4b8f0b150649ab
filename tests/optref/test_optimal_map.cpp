// Maps of the optimal allocation: agreement with direct solves, the file format, the fingerprint check,
// interpolation accuracy and flags.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "optref/optimal_map.hpp"
#include "optref/vehicle_setup.hpp"
#include "params/presets.hpp"

namespace ev4wd::optref {
namespace {

constexpr std::string_view kFingerprint = "test:vehicle-A";

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("ev4wd_optref_" + std::to_string(::getpid()) + "_" + name);
}

/// A small grid with the default spacing (1.5 m/s, 50 N, 75 N m) around a feasible region, plus Mz steps that
/// reach past the yaw capacity.
MapGrid small_grid() {
  MapGrid g;
  g.speed_m_s = GridAxis{12.5, 15.5, 3};
  g.fx_n = GridAxis{-200.0, 400.0, 13};
  g.mz_nm = GridAxis{-150.0, 1050.0, 17};
  const MapGrid d;
  EXPECT_DOUBLE_EQ(g.speed_m_s.step(), d.speed_m_s.step());
  EXPECT_DOUBLE_EQ(g.fx_n.step(), d.fx_n.step());
  EXPECT_DOUBLE_EQ(g.mz_nm.step(), d.mz_nm.step());
  return g;
}

/// One speed, coarse: for the file-format and flag tests (every test is its own process under ctest).
const OptimalMap& tiny_map() {
  static const OptimalMap m = [] {
    MapGrid g;
    g.speed_m_s = GridAxis{14.0, 14.0, 1};
    g.fx_n = GridAxis{-200.0, 400.0, 7};
    g.mz_nm = GridAxis{0.0, 1050.0, 8};  // Mz = 1050 N m is beyond the yaw capacity (about 1000 N m at Fx = 0)
    MapBuildOptions o;
    o.progress = false;
    return build_map(vehicle_setup(ev4wd::vehicle_a()), g, std::string(kFingerprint), o);
  }();
  return m;
}

const OptimalMap& shared_map() {
  static const OptimalMap m = [] {
    MapBuildOptions o;
    o.progress = false;
    o.workers = 2;
    return build_map(vehicle_setup(ev4wd::vehicle_a()), small_grid(), std::string(kFingerprint), o);
  }();
  return m;
}

TEST(OptimalMap, PointEqualsDirectSolve) {
  const OptimalMap& m = shared_map();
  AllocationSolver solver;
  int compared = 0;
  for (const auto [is, ifx, imz] : {std::array<int, 3>{0, 0, 0}, {1, 6, 4}, {2, 12, 8}, {1, 10, 12}}) {
    const MapPoint& p = m.at(is, ifx, imz);
    const Demand d{m.grid.speed_m_s.value(is), m.grid.fx_n.value(ifx), m.grid.mz_nm.value(imz)};
    const AllocationSolution s = solver.solve(make_problem(vehicle_setup(ev4wd::vehicle_a()), d));
    ASSERT_EQ(p.status, s.status) << d.speed_m_s << " " << d.fx_n << " " << d.mz_nm;
    if (!is_solved(s.status)) {
      continue;
    }
    ++compared;
    EXPECT_NEAR(p.power_w, s.power_w, 1e-6 * std::abs(s.power_w) + 1e-3);
    for (std::size_t j = 0; j < kWheels; ++j) {
      EXPECT_NEAR(p.torque_nm[j], s.torque_nm[j], 1e-4);
      EXPECT_NEAR(p.i_dt_a[j], s.i_dt_a[j], 1e-3);
      EXPECT_NEAR(p.i_qt_a[j], s.i_qt_a[j], 1e-4);
    }
  }
  EXPECT_GE(compared, 3);
}

TEST(OptimalMap, OneWorkerAndTwoWorkersAgree) {
  MapGrid g = small_grid();
  g.speed_m_s = GridAxis{14.0, 14.0, 1};
  MapBuildOptions o;
  o.progress = false;
  o.workers = 1;
  const OptimalMap a = build_map(vehicle_setup(ev4wd::vehicle_a()), g, "x", o);
  o.workers = 2;
  const OptimalMap b = build_map(vehicle_setup(ev4wd::vehicle_a()), g, "x", o);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    EXPECT_EQ(a.points[k].status, b.points[k].status);
    EXPECT_DOUBLE_EQ(a.points[k].power_w, b.points[k].power_w);  // same lines, same warm starts
  }
}

TEST(OptimalMap, RecordsInfeasibleCellsWithoutNaN) {
  const OptimalMap& m = tiny_map();
  std::size_t infeasible = 0;
  for (const MapPoint& p : m.points) {
    infeasible += p.status == SolveStatus::infeasible ? 1 : 0;
    EXPECT_TRUE(std::isfinite(p.power_w));
    EXPECT_NE(p.status, SolveStatus::failed);
  }
  EXPECT_GT(infeasible, 0u);  // Mz = 1050 N m is beyond the yaw capacity (about 1000 N m at Fx = 0)
}

TEST(OptimalMapFile, RoundTripsExactly) {
  const auto path = temp_path("roundtrip.map");
  save_map(tiny_map(), path);
  const OptimalMap back = load_map(path, kFingerprint);
  EXPECT_EQ(back.fingerprint, kFingerprint);
  EXPECT_EQ(back.grid.fx_n.count, 7);
  ASSERT_EQ(back.points.size(), tiny_map().points.size());
  for (std::size_t k = 0; k < back.points.size(); ++k) {
    const MapPoint& a = tiny_map().points[k];
    const MapPoint& b = back.points[k];
    EXPECT_EQ(a.status, b.status);
    EXPECT_EQ(a.ipopt_status, b.ipopt_status);
    EXPECT_EQ(a.power_w, b.power_w);
    EXPECT_EQ(a.torque_nm, b.torque_nm);
    EXPECT_EQ(a.i_dt_a, b.i_dt_a);
    EXPECT_EQ(a.i_qt_a, b.i_qt_a);
  }
  std::filesystem::remove(path);
}

TEST(OptimalMapFile, RefusesAnotherFingerprintNamingBoth) {
  const auto path = temp_path("fingerprint.map");
  save_map(tiny_map(), path);
  try {
    (void)load_map(path, "sha256:other-vehicle");
    FAIL() << "expected MapFingerprintMismatch";
  } catch (const MapFingerprintMismatch& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(std::string(kFingerprint)), std::string::npos) << msg;
    EXPECT_NE(msg.find("sha256:other-vehicle"), std::string::npos) << msg;
  }
  std::filesystem::remove(path);
}

TEST(OptimalMapFile, RefusesTruncatedAndForeignFiles) {
  const auto path = temp_path("truncated.map");
  save_map(tiny_map(), path);
  std::string text(static_cast<std::size_t>(std::filesystem::file_size(path)), '\0');
  {
    std::ifstream in(path, std::ios::binary);
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
  }
  {
    std::ofstream out(path, std::ios::trunc);
    out << text.substr(0, text.size() * 2 / 3);
  }
  EXPECT_THROW((void)load_map(path, kFingerprint), MapFormatError);
  {
    std::ofstream out(path, std::ios::trunc);
    out << "hello\n";
  }
  EXPECT_THROW((void)load_map(path, kFingerprint), MapFormatError);
  std::filesystem::remove(path);
}

TEST(OptimalMapInterpolation, ReproducesGridNodes) {
  const OptimalMap& m = shared_map();
  const MapPoint& p = m.at(1, 4, 2);
  const MapQuery q = interpolate(m, Demand{m.grid.speed_m_s.value(1), m.grid.fx_n.value(4), m.grid.mz_nm.value(2)});
  ASSERT_TRUE(q.valid);
  EXPECT_FALSE(q.outside_grid);
  EXPECT_NEAR(q.power_w, p.power_w, 1e-9 * std::abs(p.power_w));
  for (std::size_t j = 0; j < kWheels; ++j) {
    EXPECT_NEAR(q.torque_nm[j], p.torque_nm[j], 1e-9);
  }
}

// Stated bound at cell midpoints of the default spacing (1.5 m/s x 50 N x 75 N m), fully solved cells, 12.5..15.5 m/s:
// power within 30 W, each wheel torque within 3 N m (3 % of the rated 100.8 N m). Where it comes from: the power is
// quadratic in the demand, so the midpoint error is h^2 / 8 P''; the Mz curvature (P'' about 0.0096 W / (N m)^2 at
// 14 m/s, from P = 240.3, 267.2, 348.0 W at Mz = 0, 75, 150 N m) gives 6.7 W, the Fx curvature about 1.6 W, hence the
// 8.6 W seen in the smooth part. Larger errors (measured up to 25 W and 2.5 N m) are in cells where a wheel reaches
// its current limit, i.e. the active set changes inside the cell and the torque split has a kink.
constexpr double kMidpointPowerAbsW = 30.0;
constexpr double kMidpointTorqueNm = 3.0;

TEST(OptimalMapInterpolation, MidpointErrorIsBounded) {
  const OptimalMap& m = shared_map();
  const MapGrid& g = m.grid;
  AllocationSolver solver;
  int checked = 0;
  double worst_power = 0.0;
  double worst_torque = 0.0;
  for (int is = 0; is + 1 < g.speed_m_s.count; ++is) {
    for (int ifx = 0; ifx + 1 < g.fx_n.count; ++ifx) {
      for (int imz = 0; imz + 1 < g.mz_nm.count; ++imz) {
        const Demand d{0.5 * (g.speed_m_s.value(is) + g.speed_m_s.value(is + 1)),
                       0.5 * (g.fx_n.value(ifx) + g.fx_n.value(ifx + 1)),
                       0.5 * (g.mz_nm.value(imz) + g.mz_nm.value(imz + 1))};
        const MapQuery q = interpolate(m, d);
        if (q.near_infeasible) {
          continue;
        }
        const AllocationSolution s = solver.solve(make_problem(vehicle_setup(ev4wd::vehicle_a()), d));
        ASSERT_TRUE(is_solved(s.status));
        ++checked;
        const double dp = std::abs(q.power_w - s.power_w);
        worst_power = std::max(worst_power, dp);
        EXPECT_LE(dp, kMidpointPowerAbsW) << d.speed_m_s << " " << d.fx_n << " " << d.mz_nm;
        for (std::size_t j = 0; j < kWheels; ++j) {
          worst_torque = std::max(worst_torque, std::abs(q.torque_nm[j] - s.torque_nm[j]));
          EXPECT_LE(std::abs(q.torque_nm[j] - s.torque_nm[j]), kMidpointTorqueNm);
        }
      }
    }
  }
  EXPECT_GE(checked, 20);
  RecordProperty("worst_power_error_w", std::to_string(worst_power));
  RecordProperty("worst_torque_error_nm", std::to_string(worst_torque));
  std::printf("midpoints checked %d, worst power error %.3f W, worst torque error %.4f N m\n", checked, worst_power,
              worst_torque);
}

TEST(OptimalMapInterpolation, FlagsOutsideAndNearInfeasible) {
  const OptimalMap& m = tiny_map();
  const MapQuery out = interpolate(m, Demand{40.0, 0.0, 0.0});
  EXPECT_TRUE(out.outside_grid);
  const MapQuery edge = interpolate(m, Demand{14.0, 300.0, 1000.0});  // cell touches Mz = 1050, infeasible
  EXPECT_TRUE(edge.near_infeasible);
  const MapQuery inside = interpolate(m, Demand{14.0, 100.0, 100.0});
  EXPECT_TRUE(inside.valid);
  EXPECT_FALSE(inside.outside_grid);
  EXPECT_FALSE(inside.near_infeasible);
}

}  // namespace
}  // namespace ev4wd::optref

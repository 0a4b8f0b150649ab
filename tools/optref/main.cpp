// ev4wd-optref: loss-minimising steady-state torque allocation (Ipopt), one point or a map (docs/optref.md).
// Vehicle: the embedded vehicle A / motor set A defaults for now (optref/vehicle_a.hpp); --vehicle FILE and the
// parameter fingerprint come with the parameter files.
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "optref/allocation_solver.hpp"
#include "optref/optimal_map.hpp"
#include "optref/vehicle_a.hpp"

namespace {

using namespace ev4wd::optref;

nlohmann::json solution_json(const Demand& d, const AllocationSolution& s) {
  nlohmann::json j;
  j["demand"] = {{"speed_m_s", d.speed_m_s}, {"fx_n", d.fx_n}, {"mz_nm", d.mz_nm}};
  j["status"] = std::string(to_string(s.status));
  j["ipopt_status"] = s.ipopt_status;
  j["iterations"] = s.iterations;
  j["power_w"] = s.power_w;
  j["wheels"] = {"FL", "FR", "RL", "RR"};
  j["torque_nm"] = s.torque_nm;
  j["i_dt_a"] = s.i_dt_a;
  j["i_qt_a"] = s.i_qt_a;
  j["unallocated_fx_n"] = s.unallocated_fx_n;
  j["unallocated_mz_nm"] = s.unallocated_mz_nm;
  j["max_current_ratio"] = s.max_current_ratio;
  j["max_voltage_ratio"] = s.max_voltage_ratio;
  return j;
}

void add_axis(CLI::App* app, const std::string& name, GridAxis& a, const std::string& unit) {
  app->add_option("--" + name + "-min", a.min, name + " grid minimum (" + unit + ")")->capture_default_str();
  app->add_option("--" + name + "-max", a.max, name + " grid maximum (" + unit + ")")->capture_default_str();
  app->add_option("--" + name + "-count", a.count, name + " grid points")->capture_default_str()->check(
      CLI::Range(1, 100000));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-optref: loss-minimising steady-state torque allocation (Ipopt)"};
  app.require_subcommand(1);
  double mu = 1.0;
  bool no_friction = false;
  double rear_series_r = VehicleAConstants::rear_series_r_ohm;
  app.add_option("--mu", mu, "road adhesion for the friction limit")->capture_default_str();
  app.add_flag("--no-friction", no_friction, "drop the friction limit |T/R| <= mu Fz");
  app.add_option("--rear-series-r", rear_series_r, "series resistance on the rear pair (Ohm)")->capture_default_str();

  Demand demand;
  CLI::App* point = app.add_subcommand("point", "solve one operating point, print the optimum as JSON");
  point->add_option("--speed", demand.speed_m_s, "vehicle speed (m/s)")->required();
  point->add_option("--fx", demand.fx_n, "total longitudinal force demand (N)")->required();
  point->add_option("--mz", demand.mz_nm, "yaw moment demand (N m)")->required();

  MapGrid grid;
  std::string out;
  std::string fingerprint(kVehicleAFingerprint);
  MapBuildOptions build;
  CLI::App* map = app.add_subcommand("map", "solve a speed x Fx x Mz grid and write the map file");
  map->add_option("--out", out, "output map file")->required();
  map->add_option("--fingerprint", fingerprint, "vehicle-parameter fingerprint recorded in the map")
      ->capture_default_str();
  map->add_option("--workers", build.workers, "worker processes")->capture_default_str()->check(CLI::Range(1, 64));
  add_axis(map, "speed", grid.speed_m_s, "m/s");
  add_axis(map, "fx", grid.fx_n, "N");
  add_axis(map, "mz", grid.mz_nm, "N m");

  std::string map_in;
  CLI::App* query = app.add_subcommand("query", "interpolate a map file at one operating point (JSON)");
  query->add_option("--map", map_in, "map file")->required();
  query->add_option("--fingerprint", fingerprint, "expected vehicle-parameter fingerprint")->capture_default_str();
  query->add_option("--speed", demand.speed_m_s, "vehicle speed (m/s)")->required();
  query->add_option("--fx", demand.fx_n, "total longitudinal force demand (N)")->required();
  query->add_option("--mz", demand.mz_nm, "yaw moment demand (N m)")->required();

  CLI11_PARSE(app, argc, argv);
  try {
    const VehicleSetup vehicle = vehicle_a_setup(mu, !no_friction, rear_series_r);
    if (*point) {
      AllocationSolver solver;
      const AllocationSolution s = solver.solve(make_problem(vehicle, demand));
      std::cout << solution_json(demand, s).dump(2) << '\n';
      return is_solved(s.status) ? 0 : 2;
    }
    if (*map) {
      spdlog::info("optref map: {} x {} x {} = {} points, {} workers", grid.speed_m_s.count, grid.fx_n.count,
                   grid.mz_nm.count, grid.size(), build.workers);
      const auto t0 = std::chrono::steady_clock::now();
      const OptimalMap m = build_map(vehicle, grid, fingerprint, build);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::size_t solved = 0;
      std::size_t infeasible = 0;
      for (const MapPoint& p : m.points) {
        solved += is_solved(p.status) ? 1 : 0;
        infeasible += p.status == SolveStatus::infeasible ? 1 : 0;
      }
      save_map(m, out);
      spdlog::info("optref map: {:.1f} s, {} solved, {} infeasible, {} other; written {}", secs, solved, infeasible,
                   m.points.size() - solved - infeasible, out);
      return 0;
    }
    if (*query) {
      const OptimalMap m = load_map(map_in, fingerprint);
      const MapQuery q = interpolate(m, demand);
      nlohmann::json j;
      j["demand"] = {{"speed_m_s", demand.speed_m_s}, {"fx_n", demand.fx_n}, {"mz_nm", demand.mz_nm}};
      j["valid"] = q.valid;
      j["outside_grid"] = q.outside_grid;
      j["near_infeasible"] = q.near_infeasible;
      j["power_w"] = q.power_w;
      j["torque_nm"] = q.torque_nm;
      j["i_dt_a"] = q.i_dt_a;
      j["i_qt_a"] = q.i_qt_a;
      std::cout << j.dump(2) << '\n';
      return q.valid ? 0 : 3;
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}

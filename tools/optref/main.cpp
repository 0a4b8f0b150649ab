// ev4wd-optref: loss-minimising steady-state torque allocation (Ipopt): one point, a map, a map query, or the
// energy lower bound of a maneuver (docs/optref.md). The vehicle is a preset or a parameter file (--vehicle); maps
// and bounds record its params_fingerprint.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "optref/allocation_solver.hpp"
#include "optref/bound.hpp"
#include "optref/optimal_map.hpp"
#include "optref/vehicle_setup.hpp"
#include "params/params_io.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"

namespace {

using namespace ev4wd::optref;
using ev4wd::Maneuver;

nlohmann::json demand_json(const Demand& d) {
  return {{"speed_m_s", d.speed_m_s}, {"fx_n", d.fx_n}, {"mz_nm", d.mz_nm}};
}

nlohmann::json solution_json(const Demand& d, const AllocationSolution& s) {
  nlohmann::json j;
  j["demand"] = demand_json(d);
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
  j["max_power_ratio"] = s.max_power_ratio;
  return j;
}

/// --speed, --fx and --mz: the operating point of point and query.
void add_demand(CLI::App* app, Demand& d) {
  app->add_option("--speed", d.speed_m_s, "vehicle speed (m/s)")->required();
  app->add_option("--fx", d.fx_n, "total longitudinal force demand (N)")->required();
  app->add_option("--mz", d.mz_nm, "yaw moment demand (N m)")->required();
}

void add_axis(CLI::App* app, const std::string& name, GridAxis& a, const std::string& unit) {
  app->add_option("--" + name + "-min", a.min, name + " grid minimum (" + unit + ")")->capture_default_str();
  app->add_option("--" + name + "-max", a.max, name + " grid maximum (" + unit + ")")->capture_default_str();
  app->add_option("--" + name + "-count", a.count, name + " grid points")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
}

struct BoundRun {
  const VehicleSetup& vehicle;
  const ev4wd::VehicleParams& params;
  const std::string& vehicle_source;
  const std::string& fingerprint;
  const ev4wd::Maneuver& maneuver;
  const std::string& trace_in;
  double sample_dt_s;
  double mu;
  bool friction_limit;
  const std::string& out;
  const std::string& demand_out;
  const std::string& demand_source;
  const std::string& run_strategy;
};

/// The demand of a closed-loop run (the ev4wd-sim wiring), one sample per control step, at the measured speed.
DemandTrace run_demand(const BoundRun& b) {
  ev4wd::SimConfig cfg;
  cfg.maneuver = b.maneuver;
  cfg.vehicle = b.params;
  cfg.vehicle_source = b.vehicle_source;
  cfg.strategy = b.run_strategy;
  ev4wd::Simulation sim(cfg);
  DemandTrace trace;
  trace.dt_s = cfg.ts_s;
  trace.samples.reserve(sim.steps_total());
  sim.run([&trace](const ev4wd::StepRecord& r) {
    trace.samples.push_back(DemandSample{r.t_s, Demand{std::max(0.0, r.vx_m_s), r.fx_demand_n, r.mz_demand_nm}});
  });
  spdlog::info("optref bound: demand of a {} run of {} ({} steps), motor input energy of that run {:.3f} kJ",
               b.run_strategy, b.maneuver.name, sim.steps_done(), sim.ledger().energy().in_j / 1e3);
  return trace;
}

int run_bound(const BoundRun& b) {
  std::string source;
  DemandTrace trace;
  if (!b.trace_in.empty()) {
    source = "trace:" + b.trace_in;
    trace = trace_demand(b.trace_in);
  } else if (b.demand_source == "reference") {
    source = "reference";
    trace = reference_demand(b.params, b.maneuver);
  } else {
    source = "run:" + b.run_strategy;
    trace = run_demand(b);
  }
  const double stride_real = b.sample_dt_s / trace.dt_s;
  const auto stride = static_cast<int>(std::llround(stride_real));
  if (stride < 1 || std::abs(stride_real - stride) > 1e-6) {
    throw std::invalid_argument("--sample-dt " + std::to_string(b.sample_dt_s) +
                                " s is not a whole multiple of the demand spacing " + std::to_string(trace.dt_s) +
                                " s");
  }
  if (!b.demand_out.empty()) {
    std::ofstream d(b.demand_out);
    d << "t_s,speed_m_s,fx_n,mz_nm\n";
    for (const DemandSample& s : trace.samples) {
      d << fmt::format("{:.6g},{:.9g},{:.9g},{:.9g}\n", s.t_s, s.demand.speed_m_s, s.demand.fx_n, s.demand.mz_nm);
    }
    if (!d) {
      throw std::runtime_error(b.demand_out + ": cannot write");
    }
  }
  BoundOptions opt;
  opt.stride = stride;
  const auto t0 = std::chrono::steady_clock::now();
  const BoundResult r = energy_bound(b.vehicle, trace, opt);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json j;
  j["schema"] = "ev4wd-optref-bound/1";
  j["scenario"] = b.maneuver.name;
  j["vehicle"] = b.vehicle_source;
  j["fingerprint"] = b.fingerprint;
  j["demand_source"] = source;
  j["method"] =
      "integral over the maneuver of the least steady-state motor input power (Ipopt, exact derivatives) that "
      "meets the demanded speed, total Fx and yaw moment, all wheels at v/R (no tire slip); demand " +
      std::string(source == "reference"
                      ? "of the reference motion: the motion layer's feedforward on the ideal vehicle exactly on "
                        "the reference speed profile and path (Fx = m_eff a_ref + drag + rolling, Mz = Iz dr_ref/dt)"
                      : "the motion layer issued in a closed-loop run (" + source +
                            ": total Fx and Mz demand at the measured speed, every control step)") +
      "; midpoint rule over blocks of sample_dt_s; a demand beyond the drives' torque limits (i_dt = 0) and "
      "friction is cut to what they give, the yaw moment first, as every allocation strategy's shared guard does "
      "(counted as saturated); infeasible or unsolved blocks count Fx v only";
  if (b.vehicle.tire_slip) {
    j["method"] = j["method"].get<std::string>() +
                  "; objective the total loss (--total-loss): motor input power plus inverter losses plus each "
                  "tire's longitudinal slip power F^2 v / (p_kx1 Fz) at the static loads (linear tire)";
    j["not_included"] = {"lateral tire slip (set by the path, not by the torque split), >= 0",
                         "the longitudinal slip beyond the linear tire (the Magic Formula's force saturates, so the "
                         "real slip for a force is larger), >= 0",
                         "transients: current dynamics and magnetic-energy change, wheel-speed differences in turns"};
  } else {
    j["not_included"] = {"tire slip losses (longitudinal and lateral): outside the motor model, >= 0",
                         "transients: current dynamics and magnetic-energy change, wheel-speed differences in turns"};
  }
  j["mu"] = b.mu;
  j["friction_limit"] = b.friction_limit;
  j["duration_s"] = r.block_s * r.samples;
  j["sample_dt_s"] = r.block_s;
  j["samples"] = r.samples;
  j["solves"] = r.solves;
  j["solved"] = r.solved;
  j["infeasible"] = r.infeasible;
  j["failed"] = r.failed;
  j["saturated"] = r.saturated;
  j["bound_kj"] = r.bound_j / 1e3;
  j["bound_coarse_kj"] = r.bound_coarse_j / 1e3;
  j["error_estimate_kj"] = r.error_estimate_j / 1e3;
  j["mechanical_kj"] = r.mechanical_j / 1e3;
  j["objective"] = b.vehicle.tire_slip ? "total" : "motor";
  j["inverter_kj"] = r.inverter_j / 1e3;
  j["tire_slip_kj"] = r.tire_slip_j / 1e3;
  j["motor_losses_kj"] = (r.bound_j - r.mechanical_j) / 1e3;
  j["equal_split_kj"] = r.equal_split_j / 1e3;
  j["bound_zero_yaw_kj"] = r.bound_zero_yaw_j / 1e3;
  j["power_w"] = {{"min", r.min_power_w}, {"max", r.max_power_w}};
  j["wall_s"] = secs;
  std::ofstream f(b.out);
  f << j.dump(2) << '\n';
  if (!f) {
    throw std::runtime_error(b.out + ": cannot write");
  }
  spdlog::info(
      "optref bound {}: {:.3f} kJ (+- {:.3f} kJ integration), {} samples of {} s, {} solved, {} infeasible, "
      "{} failed, {:.1f} s; written {}",
      b.maneuver.name, r.bound_j / 1e3, r.error_estimate_j / 1e3, r.samples, r.block_s, r.solved, r.infeasible,
      r.failed, secs, b.out);
  return r.failed > 0 ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-optref: loss-minimising steady-state torque allocation (Ipopt)"};
  app.require_subcommand(1);
  double mu = 1.0;
  bool no_friction = false;
  std::string vehicle_name;
  CLI::Option* mu_opt = app.add_option("--mu", mu,
                                       "road adhesion for the friction limit (bound: default the "
                                       "scenario's)")
                            ->capture_default_str();
  app.add_flag("--no-friction", no_friction, "drop the friction limit |T/R| <= mu Fz (static loads)");
  bool total_loss = false;
  app.add_flag("--total-loss", total_loss,
               "objective: battery power, i.e. motor input power plus the tires' slip power (the inverter's losses "
               "are in it whenever the vehicle's power stage has them; docs/optref.md, \"Total loss\")");
  app.add_option("--vehicle", vehicle_name,
                 "vehicle preset (vehicle-a, vehicle-b) or parameter file (YAML); "
                 "default vehicle-a, for bound the scenario's own vehicle");

  Demand demand;
  CLI::App* point = app.add_subcommand("point", "solve one operating point, print the optimum as JSON");
  add_demand(point, demand);

  MapGrid grid;
  std::string out;
  MapBuildOptions build;
  CLI::App* map = app.add_subcommand("map", "solve a speed x Fx x Mz grid and write the map file");
  map->add_option("--out", out, "output map file")->required();
  map->add_option("--workers", build.workers, "worker processes")->capture_default_str()->check(CLI::Range(1, 64));
  add_axis(map, "speed", grid.speed_m_s, "m/s");
  add_axis(map, "fx", grid.fx_n, "N");
  add_axis(map, "mz", grid.mz_nm, "N m");

  std::string map_in;
  CLI::App* query = app.add_subcommand("query", "interpolate a map file at one operating point (JSON)");
  query->add_option("--map", map_in, "map file")->required();
  add_demand(query, demand);

  std::string scenario;
  std::string trace_in;
  std::string bound_out;
  double sample_dt_s = 0.05;
  CLI::App* bound = app.add_subcommand("bound",
                                       "energy lower bound of a maneuver: the pointwise optimum along "
                                       "its demand, integrated (JSON)");
  bound->add_option("--scenario", scenario, "built-in maneuver name or drive-cycle CSV")->required();
  std::string demand_source = "run";
  std::string run_strategy = "even";
  bound
      ->add_option("--demand", demand_source,
                   "run: the demand of a closed-loop run of this scenario (ev4wd-sim wiring, --strategy); "
                   "reference: the motion layer's feedforward on the ideal vehicle on the reference motion")
      ->capture_default_str()
      ->check(CLI::IsMember({"run", "reference"}));
  bound->add_option("--strategy", run_strategy, "strategy of the run (--demand run)")->capture_default_str();
  bound->add_option("--trace", trace_in, "take the demand from this ev4wd-sim trace.csv (a recorded run)");
  bound->add_option("--sample-dt", sample_dt_s, "integration block (s): one Ipopt solve per block")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bound->add_option("--out", bound_out, "output JSON file")->required();
  std::string demand_out;
  bound->add_option("--demand-out", demand_out, "also write the demand trace used (CSV: t_s, speed, Fx, Mz)");

  CLI11_PARSE(app, argc, argv);
  try {
    std::string vehicle_source = vehicle_name.empty() ? std::string("vehicle-a") : vehicle_name;
    Maneuver maneuver;
    if (*bound) {
      maneuver = ev4wd::load_maneuver(scenario);
      if (vehicle_name.empty()) {
        vehicle_source = maneuver.default_vehicle;
      }
      if (mu_opt->count() == 0) {
        mu = maneuver.mu;
      }
    }
    const ev4wd::VehicleParams params = ev4wd::vehicle_from_name_or_file(vehicle_source);
    const std::string fingerprint = vehicle_fingerprint(params);
    VehicleSetup vehicle = vehicle_setup(params, mu, !no_friction);
    vehicle.tire_slip = total_loss;
    if (*point) {
      AllocationSolver solver;
      const AllocationSolution s = solver.solve(make_problem(vehicle, demand));
      std::cout << solution_json(demand, s).dump(2) << '\n';
      return is_solved(s.status) ? 0 : 2;
    }
    if (*map) {
      spdlog::info("optref map: {} x {} x {} = {} points, {} workers, vehicle {} [{}]", grid.speed_m_s.count,
                   grid.fx_n.count, grid.mz_nm.count, grid.size(), build.workers, vehicle_source, fingerprint);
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
      j["demand"] = demand_json(demand);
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
    if (*bound) {
      return run_bound(BoundRun{vehicle, params, vehicle_source, fingerprint, maneuver, trace_in, sample_dt_s, mu,
                                !no_friction, bound_out, demand_out, demand_source, run_strategy});
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}

// ev4wd-sim: one scenario, one strategy, one process, 1 kHz control, as fast as the machine allows.
// Writes DIR/trace.csv (and DIR/trace.mat with --mat) and DIR/summary.json.
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "alloc/strategy.hpp"
#include "core/cli_validators.hpp"
#include "params/params_io.hpp"
#include "params/presets.hpp"
#include "scenario/maneuver.hpp"
#include "sim/simulation.hpp"
#include "sim/summary.hpp"
#include "sim/trace.hpp"

namespace {

class ProgressBar {
 public:
  explicit ProgressBar(std::uint64_t total) : total_(total), enabled_(isatty(STDERR_FILENO) != 0) {}
  void update(std::uint64_t done) {
    if (!enabled_ || total_ == 0) {
      return;
    }
    const auto pct = static_cast<int>(100 * done / total_);
    if (pct == last_) {
      return;
    }
    last_ = pct;
    const int width = 40;
    const int filled = pct * width / 100;
    std::fprintf(stderr, "\r[%.*s%*s] %3d%%", filled, "########################################", width - filled, "",
                 pct);
    if (done == total_) {
      std::fputc('\n', stderr);
    }
  }

 private:
  std::uint64_t total_;
  bool enabled_;
  int last_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-sim: single-process simulation of one maneuver with one allocation strategy"};
  std::string scenario = "nedc";
  std::string strategy = "even";
  std::string vehicle;
  std::string map_path;
  std::string d_axis = "zero";
  std::string out_dir = "out";
  bool mat = false;
  bool no_trace = false;
  int trace_every = 10;
  std::string log_level = "info";
  bool list = false;
  double duration_s = 0.0;
  std::vector<std::string> options;
  std::string record_qps;
  app.add_option("--scenario", scenario, "built-in maneuver name or drive-cycle CSV file")->capture_default_str();
  app.add_option("--strategy", strategy, "allocation strategy")->capture_default_str();
  app.add_option("--vehicle", vehicle,
                 "vehicle parameter file (YAML) or preset (vehicle-a, vehicle-b); default: "
                 "the scenario's own vehicle");
  app.add_option("--map", map_path,
                 "optref map file for strategies that use one (map-opt); built for the same "
                 "vehicle parameters (ev4wd-optref map --vehicle ...)");
  app.add_option("--d-axis", d_axis,
                 "wheel FOC d-axis policy: zero (i_dt = 0) or loss-min (closed-form "
                 "loss-minimising i_dt), for every strategy's torque commands")
      ->capture_default_str()
      ->check(CLI::IsMember({"zero", "loss-min"}));
  app.add_option("--duration", duration_s, "simulate only the first S seconds of the maneuver (0: all of it)")
      ->check(ev4wd::cli::non_negative_seconds());
  app.add_option("--out", out_dir, "output folder")->capture_default_str();
  app.add_flag("--mat", mat, "also write the trace as a MATLAB .mat file");
  app.add_option("--trace-every", trace_every, "keep one step in N in the trace (1 = every step)")
      ->check(ev4wd::cli::positive_integer())
      ->capture_default_str();
  app.add_flag("--no-trace", no_trace, "write no trace, only summary.json");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  app.add_option("--option", options, "strategy option KEY=VALUE, repeatable (e.g. mpc.horizon=6)");
  app.add_option("--record-qps", record_qps, "append every QP the strategy solves to FILE (debug; slows the run)");
  app.add_flag("--list", list, "list scenarios and strategies, then exit");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  if (list) {
    std::cout << "scenarios:";
    for (const auto& n : ev4wd::builtin_maneuver_names()) {
      std::cout << ' ' << n;
    }
    std::cout << "\nstrategies:";
    for (const auto& n : ev4wd::strategy_names()) {
      std::cout << ' ' << n;
    }
    std::cout << '\n';
    return 0;
  }

  try {
    ev4wd::RunSetup setup;
    setup.scenario = scenario;
    setup.vehicle = vehicle;
    setup.strategy = strategy;
    setup.strategy_options = options;
    setup.map_path = map_path;
    setup.d_axis = d_axis;
    setup.duration_s = duration_s;
    setup.record_qps_path = record_qps;
    const ev4wd::SimConfig cfg = ev4wd::make_sim_config(setup);
    std::filesystem::create_directories(out_dir);
    ev4wd::Simulation sim(cfg);
    spdlog::info("scenario {} ({:.1f} s, {} steps), strategy {}, vehicle {} [{}], d-axis {}", cfg.maneuver.name,
                 cfg.maneuver.duration_s, sim.steps_total(), strategy, cfg.vehicle_source,
                 ev4wd::params_fingerprint(cfg.vehicle), d_axis);
    std::unique_ptr<ev4wd::TraceWriter> trace;
    if (!no_trace) {
      trace =
          std::make_unique<ev4wd::TraceWriter>(out_dir + "/trace.csv", mat ? out_dir + "/trace.mat" : "", trace_every);
    }
    ProgressBar bar(sim.steps_total());
    const auto t0 = std::chrono::steady_clock::now();
    sim.run([&](const ev4wd::StepRecord& r) {
      if (trace) {
        trace->add(r);
      }
      if ((r.step & 1023U) == 0 || r.step + 1 == sim.steps_total()) {
        bar.update(r.step + 1);
      }
    });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (trace) {
      trace->close();
    }
    const auto& clamped = sim.plant_torque_clamped();
    if (clamped[0] + clamped[1] + clamped[2] + clamped[3] > 0) {
      spdlog::warn("wheel torques clamped by the plant to the drive's limits (steps): fl {}, fr {}, rl {}, rr {}",
                   clamped[0], clamped[1], clamped[2], clamped[3]);
    }
    nlohmann::json summary = ev4wd::make_summary(ev4wd::summary_meta(cfg, strategy, wall), sim.ledger());
    summary["strategy_diagnostics"] = ev4wd::diagnostics_json(sim.strategy().diagnostics());
    ev4wd::write_json_file(out_dir + "/summary.json", summary);
    spdlog::info("energy {:.3f} kJ, balance error {:.2e}, vx max error {:.3f} km/h, wall {:.2f} s ({:.0f}x real time)",
                 summary["energy_kj"].get<double>(), summary["energy_balance_rel_error"].get<double>(),
                 summary["tracking_max_abs"]["vx_kmh"].get<double>(), wall, summary["realtime_factor"].get<double>());
    spdlog::info("wrote {}/summary.json", out_dir);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}

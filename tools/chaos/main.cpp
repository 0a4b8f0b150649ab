// ev4wd-chaos: fault campaigns against the live distributed system, and their report (docs/faults.md).
//   ev4wd-chaos plan CAMPAIGN.yaml [--seed N]         the faults the campaign expands to (JSON lines), nothing run
//   ev4wd-chaos run CAMPAIGN.yaml --out DIR [...]     start the system (deploy/ev4wd-up, real time), inject, record
//   ev4wd-chaos run CAMPAIGN.yaml --attach --domain N --out DIR   the same against a system already running
//   ev4wd-chaos report DIR [--run RUNDIR]             DIR/report.md, report.json and PNG plots
#include <iostream>

#include "campaign.hpp"
#include "report.hpp"
#include "run.hpp"
#include "runtime/shell.hpp"

int main(int argc, char** argv) {
  using namespace ev4wd::chaos;
  CLI::App app{"ev4wd-chaos: scripted and random fault campaigns against the live system, and their report"};
  app.require_subcommand(1);
  std::string campaign_path;
  long long seed = -1;
  auto* plan = app.add_subcommand("plan", "print the faults a campaign expands to (JSON lines), run nothing");
  plan->add_option("campaign", campaign_path, "campaign file (YAML)")->required()->check(CLI::ExistingFile);
  plan->add_option("--seed", seed, "override the random campaign's seed");

  RunOptions ro;
  std::string log_level = "info";
  auto* run = app.add_subcommand("run", "run a campaign against a real-time system (started here, or --attach)");
  run->add_option("campaign", campaign_path, "campaign file (YAML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", ro.out_dir, "output folder: faults.jsonl, chaos.json, campaign.json, run/")
      ->capture_default_str();
  run->add_option("--seed", seed, "override the random campaign's seed");
  run->add_option("--bin-dir", ro.bin_dir, "where ev4wd-launch and the services are (default: next to this one)");
  run->add_option("--domain", ro.domain, "DDS domain id (default: 100 + pid % 100)")
      ->check(ev4wd::svc::domain_id_validator());
  run->add_option("--dds-config", ro.dds_config, "Cyclone XML for the system (passed to the launcher)");
  run->add_flag("--attach", ro.attach, "a system already running on --domain (started by deploy/ev4wd-up)");
  run->add_option("--launcher-arg", ro.launcher_args, "one more launcher argument (repeatable)");
  run->add_option("--log-level", log_level, "this tool's log level")->capture_default_str();

  std::string dir;
  ReportOptions rep;
  bool no_plots = false;
  auto* report = app.add_subcommand("report", "write DIR/report.md, report.json and PNG plots of a campaign run");
  report->add_option("dir", dir, "the campaign's output folder (ev4wd-chaos run --out)")
      ->required()
      ->check(CLI::ExistingDirectory);
  report->add_option("--window", rep.window_s, "seconds after a fault in which its effects are looked for")
      ->capture_default_str();
  report->add_flag("--no-plots", no_plots, "no PNG");
  report->add_option("--run", rep.run_dir,
                     "the system's output folder (summary.json, trace.csv; default: DIR/run, where `run` puts it; "
                     "with --attach: the launcher's --out)");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    if (*plan || *run) {
      Campaign c = load_campaign(campaign_path);
      if (seed >= 0) {
        if (!c.random) {
          throw std::invalid_argument(campaign_path + ": --seed given but the campaign has no 'random' part");
        }
        c.random->seed = static_cast<std::uint64_t>(seed);
      }
      if (*plan) {
        const auto faults = expand(c, 1e-3);
        for (std::size_t i = 0; i < faults.size(); ++i) {
          auto j = to_json(faults[i]);
          j["index"] = i;
          std::cout << j.dump() << '\n';
        }
        return 0;
      }
      return run_campaign(c, ro);
    }
    rep.plots = !no_plots;
    const auto j = make_report(dir, rep);
    std::cout << dir << "/report.md: " << j["faults_injected"] << " faults, " << j["wheel_faults_detected"] << " of "
              << j["wheel_faults"] << " wheel faults detected, " << j["rejoined"] << " of " << j["restarts_and_stops"]
              << " taken back, " << j["leftover_processes"] << " left running, " << j["crashes"] << " crashes, "
              << j["incomplete_records"] << " incomplete records\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "ev4wd-chaos: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ev4wd-chaos: " << e.what() << '\n';
    return 1;
  }
}

#include "runtime/options.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/cli_validators.hpp"
#include "params/params_io.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd::svc {

namespace {

/// Why Cyclone DDS would refuse domain id `id`; empty if it accepts it.
std::string domain_id_problem(long id) {
  if (id >= 0 && id <= kMaxDomainId) {
    return {};
  }
  return "DDS domain id " + std::to_string(id) + " is out of range 0.." + std::to_string(kMaxDomainId);
}

}  // namespace

void check_domain_id(int id) {
  const std::string problem = domain_id_problem(id);
  if (!problem.empty()) {
    throw std::invalid_argument(problem);
  }
}

CLI::Validator domain_id_validator() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long id = std::strtol(text.c_str(), &end, 10);
        if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
          return "DDS domain id must be an integer in 0.." + std::to_string(kMaxDomainId) + " (got '" + text + "')";
        }
        return domain_id_problem(id);
      },
      "0.." + std::to_string(kMaxDomainId));
}

void add_common_options(CLI::App& app, ServiceOptions& o) {
  app.set_config("--config", "", "read options from this file (TOML / INI: key = value)");
  app.add_option("--domain", o.domain_id, "DDS domain id")->check(domain_id_validator())->capture_default_str();
  app.add_option("--run-id", o.run_id,
                 "the run this process belongs to (the launcher's; 0: the first RUN_START seen); RunControl of other "
                 "runs is ignored");
  app.add_option("--mode", o.mode, "clock: lockstep or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--scenario", o.scenario, "built-in maneuver name or drive-cycle CSV")->capture_default_str();
  app.add_option("--strategy", o.strategy, "allocation strategy")->capture_default_str();
  app.add_option("--vehicle", o.vehicle, "vehicle preset or YAML file (default: the scenario's)");
  app.add_option("--duration", o.duration_s, "run only the first S seconds of the maneuver (0: all)")
      ->check(cli::non_negative_seconds());
  app.add_option("--wheel-processes", o.wheel_processes, "processes hosting the wheels (for discovery)")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  app.add_option("--wheel-writers", o.wheel_writers, "WheelState writers in the system (for discovery)")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  app.add_option("--recorder", o.recorder, "a recorder takes part (for discovery)")->capture_default_str();
  app.add_option("--log-file", o.log_file, "also log to this file");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")->capture_default_str();
  app.add_option("--rt-priority", o.rt_priority, "real time: SCHED_FIFO priority, used when permitted (0: none)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", o.cpu, "real time: pin the control thread to this CPU (-1: none)");
  app.add_option("--option", o.strategy_options, "strategy option KEY=VALUE, repeatable (as ev4wd-sim --option)");
  app.add_option("--map", o.map_path, "optref map file for strategies that use one (as ev4wd-sim --map)");
  app.add_option("--d-axis", o.d_axis, "wheel FOC d-axis policy: zero or loss-min (as ev4wd-sim --d-axis)")
      ->check(CLI::IsMember({"zero", "loss-min"}))
      ->capture_default_str();
  app.add_option("--security", o.security_dir,
                 "DDS Security: the PKI directory (deploy/security/make-pki); the participant authenticates as this "
                 "service's role and gets only its permissions (docs/security.md)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--transport", o.transport,
                 "DDS transport: udp, or shm (shared memory through iceoryx's RouDi, one host; falls back to udp with "
                 "a warning if no RouDi answers within 2 s or DDS Security is on; docs/dds.md, \"Transport\")")
      ->check(CLI::IsMember({"udp", "shm"}))
      ->capture_default_str();
  app.add_option("--dds-rt-priority", o.dds_rt_priority,
                 "real time: SCHED_FIFO priority for this process's Cyclone DDS threads named by --dds-rt-threads (the "
                 "receive and delivery threads every sample passes through; 0: leave them as Cyclone made them; "
                 "default: --rt-priority's)")
      ->check(CLI::Range(0, 99));
  app.add_option("--dds-rt-threads", o.dds_rt_threads, "real time: the Cyclone DDS threads --dds-rt-priority raises")
      ->check(
          CLI::IsMember({"recv", "recvUC", "recvMC", "dq.user", "iox.listener", "dq.builtins", "tev", "gc", "lease"}))
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--rt-report-file", o.rt_report_file,
                 "real time: write what scheduling was asked and granted, the page faults and context switches of "
                 "the run and the service's part of the loop budget (JSON) at the end");
  app.add_option("--phase-us", o.phase_us, "real time: tick offset within the control period, us")
      ->check(CLI::Range(0.0, 999.0));
}

void setup_logging(const std::string& name, const ServiceOptions& o) {
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!o.log_file.empty()) {
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(o.log_file, true));
  }
  auto logger = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  logger->set_level(spdlog::level::from_str(o.log_level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

SimConfig make_sim_config(const ServiceOptions& o) {
  RunSetup setup;
  setup.scenario = o.scenario;
  setup.vehicle = o.vehicle;
  setup.strategy = o.strategy;
  setup.strategy_options = o.strategy_options;
  setup.map_path = o.map_path;
  setup.d_axis = o.d_axis;
  setup.duration_s = o.duration_s;
  setup.period_s = o.period_s;
  return ev4wd::make_sim_config(setup);
}

}  // namespace ev4wd::svc

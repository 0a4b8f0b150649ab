// ev4wd-spy: watches a live ev4wd system on a DDS domain as a passive observer (readers only, QoS that cannot
// hold back a writer: tools/spy/spy.hpp) and reports every --interval seconds, as a plain-text block or as one
// JSON object per line (--json): services and run commands, wheels (liveliness, state, command, health), the
// allocator, the vehicle and its demand, sample rates and step gaps per topic. docs/spy.md.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "shell/options.hpp"
#include "shell/shell.hpp"
#include "spy.hpp"

namespace {

using namespace ev4wd;
namespace fs = std::filesystem;

// How often the readers are drained: with kObserverDepth samples kept per instance, up to 100 kHz per instance.
constexpr auto kPoll = std::chrono::milliseconds(10);

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ev4wd-spy: watch a running ev4wd system on a DDS domain (readers only; docs/spy.md)"};
  int domain = 0;
  std::string dds_config;
  double interval_s = 1.0;
  double duration_s = 0.0;
  bool json = false;
  std::vector<std::string> topics;
  std::string output = "-";
  std::string log_level = "warn";
  std::string subscribe = "run";
  std::string security_dir;
  app.add_option("--domain", domain, "DDS domain id of the system")->check(CLI::Range(0, 230))->capture_default_str();
  app.add_option("--dds-config", dds_config,
                 "Cyclone XML, as the services use (default: $CYCLONEDDS_URI, else deploy/cyclonedds/single-host.xml)")
      ->check(CLI::ExistingFile);
  app.add_option("--interval", interval_s, "seconds between reports")
      ->check(CLI::Range(0.01, 86400.0))
      ->capture_default_str();
  app.add_option("--duration", duration_s, "stop after S seconds (0: until SIGINT / SIGTERM)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  app.add_flag("--json", json, "one JSON object per report and line (JSON lines) instead of the text table");
  app.add_option("--topics", topics,
                 "subscribe only to these (comma-separated): all, status, run, wheel-state, wheel-command, vehicle, "
                 "demand, allocator, plant-step (default: all but plant-step)")
      ->delimiter(',');
  app.add_option("--subscribe", subscribe,
                 "run: read the per-step topics only while a run is started (RUN_START .. RUN_STOP), so the spy is "
                 "never counted in the services' start barriers; always: from the start (a system without RunControl)")
      ->check(CLI::IsMember({"run", "always"}))
      ->capture_default_str();
  app.add_option(
         "--security", security_dir,
         "DDS Security: authenticate as the read-only spy identity of the PKI in DIR (deploy/security/make-pki; "
         "needed to see a secured system, docs/security.md)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--output", output, "write the reports to this file instead of stdout ('-')")->capture_default_str();
  app.add_option("--log-level", log_level, "diagnostics on stderr: trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the message (or the help)
    return rc == 0 ? 0 : 2;
  }
  spy::Groups groups;
  try {
    groups = spy::parse_groups(topics);
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 2;
  }
  svc::ServiceOptions log_options;
  log_options.log_level = log_level;
  svc::setup_logging("ev4wd-spy", log_options);

  std::ofstream file;
  if (output != "-") {
    file.open(output, std::ios::out | std::ios::trunc);
    if (!file) {
      std::cerr << "--output " << output << ": cannot write\n";
      return 2;
    }
  }
  std::ostream& out = output == "-" ? std::cout : file;

  if (!dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(dds_config).string()).c_str(), 1);
  } else if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_DEPLOY_DIR) + "/cyclonedds/single-host.xml").c_str(), 1);
  }
  dds::ShutdownSignal shutdown;
  std::uint64_t report_errors = 0;
  try {
    dds::Participant participant = dds::make_participant(static_cast<dds_domainid_t>(domain), security_dir, "spy");
    spy::Spy spy(participant, groups, subscribe == "run" ? spy::Subscribe::kRun : spy::Subscribe::kAlways);
    spdlog::info("watching domain {} ({}), topics {}", domain, std::getenv("CYCLONEDDS_URI"),
                 spy::join_names(groups.names(), "none"));
    const auto t0 = std::chrono::steady_clock::now();
    const auto interval =
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(interval_s));
    const auto end = duration_s > 0.0 ? t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                 std::chrono::duration<double>(duration_s))
                                      : std::chrono::steady_clock::time_point::max();
    auto last_report = t0;
    auto next_report = t0 + interval;
    auto emit = [&](std::chrono::steady_clock::time_point now, bool final) {
      // A report must never end the spy: a failure is logged and counted, the next interval goes on.
      try {
        const double t_s = std::chrono::duration<double>(now - t0).count();
        const double dt_s = std::chrono::duration<double>(now - last_report).count();
        nlohmann::json r = spy.report(svc::now_ns(), t_s, dt_s, final);
        r["spy"]["domain"] = domain;
        r["spy"]["report_errors"] = report_errors;
        if (json) {
          out << r.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
        } else {
          out << spy::render_text(r) << '\n';
        }
        out.flush();
      } catch (const std::exception& e) {
        ++report_errors;
        spdlog::error("report failed: {}", e.what());
      }
      last_report = now;
    };
    for (;;) {
      spy.poll(svc::now_ns());
      const auto now = std::chrono::steady_clock::now();
      if (dds::ShutdownSignal::requested() || now >= end) {
        break;
      }
      if (now >= next_report) {
        emit(now, false);
        next_report += interval;
        if (next_report <= now) {
          next_report = now + interval;  // the spy itself was not scheduled for a whole interval
        }
      }
      std::this_thread::sleep_until(std::min({now + kPoll, next_report, end}));
    }
    spy.poll(svc::now_ns());
    emit(std::chrono::steady_clock::now(), true);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}

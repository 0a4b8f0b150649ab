#include "cli.hpp"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "runtime/options.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::spy {

void add_common(CLI::App& app, CommonOptions& o) {
  app.add_option("--domain", o.domain, "DDS domain id of the system")->check(CLI::Range(0, 230))->capture_default_str();
  app.add_option("--dds-config", o.dds_config,
                 "Cyclone XML, as the services use (default: $CYCLONEDDS_URI, else deploy/cyclonedds/single-host.xml)")
      ->check(CLI::ExistingFile);
  app.add_flag("--json", o.json, "JSON lines (one object per line) instead of text");
  app.add_option("--topic", o.topic, "only topics whose name matches this regular expression (ECMAScript, whole name)");
  app.add_option("--type", o.type, "only topics whose type name matches this regular expression");
  app.add_option("--output", o.output, "write to this file instead of stdout ('-')")->capture_default_str();
  app.add_option(
         "--security", o.security_dir,
         "DDS Security: authenticate as the read-only spy identity of the PKI in DIR (deploy/security/make-pki; "
         "needed to see a secured system, docs/security.md)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--transport", o.transport,
                 "DDS transport: udp (sees any system, also one on shm) or shm (reads through iceoryx's RouDi; udp "
                 "with a warning if no RouDi answers within 2 s or with --security)")
      ->check(CLI::IsMember({"udp", "shm"}))
      ->capture_default_str();
  app.add_option("--log-level", o.log_level, "diagnostics on stderr: trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
}

void add_discovery_wait(CLI::App& app, double& wait_s) {
  app.add_option("--wait", wait_s, "seconds to listen to discovery before listing")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
}

void add_duration(CLI::App& app, double& duration_s, const std::string& help) {
  app.add_option("--duration", duration_s, help)->check(CLI::Range(0.0, 1e9))->capture_default_str();
}

void add_lookup_timeout(CLI::App& app, double& lookup_s, const std::string& help) {
  app.add_option("--lookup-timeout", lookup_s, help)->check(CLI::Range(0.1, 600.0))->capture_default_str();
}

void add_report_timing(CLI::App& app, double& interval_s, double& duration_s) {
  app.add_option("--interval", interval_s, "seconds between reports")
      ->check(CLI::Range(0.01, 86400.0))
      ->capture_default_str();
  add_duration(app, duration_s);
}

std::optional<int> parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the message (or the help)
    return rc == 0 ? 0 : 2;
  }
  return std::nullopt;
}

int run_listing(int argc, char** argv, const char* title, const char* tool,
                const std::function<int(Session&, Discovery&)>& list) {
  Command app{title};
  double wait_s = 3.0;
  add_discovery_wait(app, wait_s);
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  return in_session(app.common, tool, [&](Session& session) {
    Discovery d(session.participant());
    d.settle(wait_s);
    return list(session, d);
  });
}

namespace {

Filters make_filters(const CommonOptions& o) {
  try {
    return Filters(o.topic, o.type);
  } catch (const std::regex_error& e) {
    throw UsageError(std::string("--topic / --type: not a regular expression: ") + e.what());
  }
}

}  // namespace

Session::Session(const CommonOptions& o, const char* tool) : options_(o), filters_(make_filters(o)) {
  svc::ServiceOptions log_options;
  log_options.log_level = o.log_level;
  svc::setup_logging(tool, log_options);
  if (o.output != "-") {
    file_.open(o.output, std::ios::out | std::ios::trunc);
    if (!file_) {
      throw UsageError("--output " + o.output + ": cannot write");
    }
  }
  namespace fs = std::filesystem;
  if (!o.dds_config.empty()) {
    setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(o.dds_config).string()).c_str(), 1);
  } else if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", ("file://" + std::string(EV4WD_DEPLOY_DIR) + "/cyclonedds/single-host.xml").c_str(), 1);
  }
  const dds::TransportChoice t = dds::use_transport(dds::parse_transport(o.transport), !o.security_dir.empty(), 2.0);
  if (!t.reason.empty()) {
    spdlog::warn("--transport shm refused: {}; falling back to udp", t.reason);
  }
  participant_ = std::make_unique<dds::Participant>(
      dds::make_participant(static_cast<dds_domainid_t>(o.domain), o.security_dir, "spy"));
}

void Session::line(const std::string& s) {
  out() << s << '\n';
  out().flush();
}

void Session::json_line(const nlohmann::json& j) {
  line(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

void Session::sample_line(const nlohmann::ordered_json& j) {
  line(j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace));
}

double elapsed_s() {
  static const auto t0 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::chrono::steady_clock::duration steady_duration(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s));
}

std::chrono::steady_clock::time_point deadline(double duration_s, std::chrono::steady_clock::time_point from) {
  return duration_s > 0.0 ? from + steady_duration(duration_s) : std::chrono::steady_clock::time_point::max();
}

}  // namespace ev4wd::spy

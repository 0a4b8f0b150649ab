// What every subcommand of ev4wd-spy shares: the common options (--domain, --dds-config, --json, --topic and
// --type filters, --output, --log-level), their checks (a bad one exits 2 with a message naming it), the Cyclone
// configuration, the output stream, and the one DDS participant of the spy.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "dds/all.hpp"
#include "discovery.hpp"

namespace ev4wd::spy {

struct CommonOptions {
  int domain = 0;
  std::string dds_config;
  bool json = false;
  std::string topic;  // regular expression on topic names
  std::string type;   // regular expression on type names
  std::string output = "-";
  std::string log_level = "warn";
  std::string security_dir;       // DDS Security: the PKI whose read-only `spy` identity to use (docs/security.md)
  std::string transport = "udp";  // udp | shm (docs/dds.md, "Transport"): either sees a system on either
};

/// Adds the common options to a subcommand's parser.
void add_common(CLI::App& app, CommonOptions& o);
/// A subcommand's parser, the common options already added to it (their values in `common`).
class Command : public CLI::App {
 public:
  explicit Command(const std::string& title) : CLI::App(title) { add_common(*this, common); }
  CommonOptions common;
};

/// Adds --wait S: how long a listing subcommand (ps, ls) listens to discovery before it lists.
void add_discovery_wait(CLI::App& app, double& wait_s);
/// Adds --duration S (0 to 1e9 s; 0: no end), `help` saying what else ends the subcommand.
void add_duration(CLI::App& app, double& duration_s,
                  const std::string& help = "stop after S seconds (0: until SIGINT / SIGTERM)");
/// Adds --lookup-timeout S (0.1 to 600 s): how long to wait for a writer's type by type lookup.
void add_lookup_timeout(CLI::App& app, double& lookup_s, const std::string& help = "seconds to wait for a type lookup");
/// Adds --interval S and --duration S of a subcommand that reports periodically (top, hz, bw).
void add_report_timing(CLI::App& app, double& interval_s, double& duration_s);

/// Parses; returns nullopt to go on, or the exit code (0 for --help, 2 for a bad command line, message printed).
std::optional<int> parse(CLI::App& app, int argc, char** argv);

/// The checked options, the Cyclone configuration (CYCLONEDDS_URI), logging, the output and the participant.
/// Throws UsageError (exit 2) for a bad filter or output, dds::DdsError (exit 1) if DDS cannot be set up.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Session {
 public:
  explicit Session(const CommonOptions& o, const char* tool);
  [[nodiscard]] std::ostream& out() { return file_.is_open() ? file_ : std::cout; }
  /// Writes one line and flushes (reports are read live, e.g. through a pipe).
  void line(const std::string& s);
  void json_line(const nlohmann::json& j);
  void sample_line(const nlohmann::ordered_json& j);
  [[nodiscard]] const Filters& filters() const { return filters_; }
  [[nodiscard]] const dds::Participant& participant() const { return *participant_; }
  [[nodiscard]] const CommonOptions& options() const { return options_; }

 private:
  CommonOptions options_;
  Filters filters_;
  std::ofstream file_;
  std::unique_ptr<dds::Participant> participant_;
};

/// Runs `body` and maps its exceptions to exit codes (UsageError: 2, anything else: 1), the message on stderr.
template <typename F>
int guarded(F&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ev4wd-spy: " << e.what() << '\n';
    return 1;
  }
}

/// Runs `body(session)` under guarded(), with the session of `tool` and SIGINT / SIGTERM caught
/// (dds::ShutdownSignal) for as long as it runs; returns its exit code.
template <typename F>
int in_session(const CommonOptions& common, const char* tool, F&& body) {
  return guarded([&] {
    Session session(common, tool);
    dds::ShutdownSignal shutdown;
    return body(session);
  });
}

/// A listing subcommand (ps, ls): the common options and --wait, the session, discovery listened to for --wait
/// seconds, then `list` under guarded(); returns the exit code.
int run_listing(int argc, char** argv, const char* title, const char* tool,
                const std::function<int(Session&, Discovery&)>& list);

/// Seconds on the steady clock since the first call.
double elapsed_s();

/// `s` seconds as a steady-clock duration.
std::chrono::steady_clock::duration steady_duration(double s);
/// The end of a --duration: `from` + duration_s, or never (time_point::max) for 0.
std::chrono::steady_clock::time_point deadline(
    double duration_s, std::chrono::steady_clock::time_point from = std::chrono::steady_clock::now());

/// When the periodic reports of top, hz and bw are due: every interval from t0; after a report late by a whole
/// interval (the spy itself was not scheduled) the next one is an interval from then.
class ReportSchedule {
 public:
  ReportSchedule(std::chrono::steady_clock::time_point t0, double interval_s)
      : interval_(steady_duration(interval_s)), next_(t0 + interval_) {}
  /// True if a report is due at `now` (the one after it then scheduled).
  bool due(std::chrono::steady_clock::time_point now) {
    if (now < next_) {
      return false;
    }
    next_ += interval_;
    if (next_ <= now) {
      next_ = now + interval_;
    }
    return true;
  }
  [[nodiscard]] std::chrono::steady_clock::time_point next() const { return next_; }

 private:
  std::chrono::steady_clock::duration interval_;
  std::chrono::steady_clock::time_point next_;
};

}  // namespace ev4wd::spy

// ev4wd-spy top (also ev4wd-spy without a subcommand): watches a live ev4wd system (readers only, QoS that
// cannot hold back a writer: spy.hpp) and reports every --interval seconds, as a plain-text block or as one JSON
// object per line (--json): services and run commands, wheels (liveliness, state, command, health), the
// allocator, the vehicle and its demand, sample rates, step gaps and incompatible writers per topic.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <iostream>
#include <thread>

#include "cli.hpp"
#include "commands.hpp"
#include "runtime/shell.hpp"
#include "spy.hpp"

namespace ev4wd::spy {

namespace {

// How often the readers are drained: with kObserverDepth samples kept per instance, up to 100 kHz per instance.
constexpr auto kPoll = std::chrono::milliseconds(10);

}  // namespace

int run_top(int argc, char** argv) {
  Command app{
      "ev4wd-spy top: watch a running ev4wd system on a DDS domain (readers only; docs/spy.md). "
      "Other subcommands: ps, ls, events, echo, typeof, hz, bw (ev4wd-spy help)"};
  double interval_s = 1.0;
  double duration_s = 0.0;
  std::vector<std::string> topics;
  std::string subscribe = "always";
  add_report_timing(app, interval_s, duration_s);
  app.add_option("--topics", topics,
                 "subscribe only to these (comma-separated): all, status, run, wheel-state, wheel-command, vehicle, "
                 "demand, allocator, plant-step (default: all but plant-step)")
      ->delimiter(',');
  app.add_option("--subscribe", subscribe,
                 "always: read the per-step topics from the start (step 0 included; the services' start barriers "
                 "count only reliable readers, the spy's are best effort); run: only from RUN_START to RUN_STOP")
      ->check(CLI::IsMember({"run", "always"}))
      ->capture_default_str();
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  Groups groups;
  try {
    groups = parse_groups(topics);
    groups = filter_groups(groups, Filters(app.common.topic, app.common.type));
  } catch (const std::regex_error& e) {
    std::cerr << "--topic / --type: not a regular expression: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 2;
  }
  return in_session(app.common, "ev4wd-spy", [&](Session& session) {
    std::uint64_t report_errors = 0;
    const bool json = app.common.json;
    const int domain = app.common.domain;
    std::ostream& out = session.out();
    Spy spy(session.participant(), groups, subscribe == "run" ? Subscribe::kRun : Subscribe::kAlways);
    spdlog::info("watching domain {} ({}), topics {}", domain, std::getenv("CYCLONEDDS_URI"),
                 join_names(groups.names(), "none"));
    const auto t0 = std::chrono::steady_clock::now();
    const auto end = deadline(duration_s, t0);
    ReportSchedule schedule(t0, interval_s);
    auto last_report = t0;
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
          out << render_text(r) << '\n';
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
      if (schedule.due(now)) {
        emit(now, false);
      }
      std::this_thread::sleep_until(std::min({now + kPoll, schedule.next(), end}));
    }
    spy.poll(svc::now_ns());
    emit(std::chrono::steady_clock::now(), true);
    return 0;
  });
}

}  // namespace ev4wd::spy

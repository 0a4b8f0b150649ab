// ev4wd-launch (run it as deploy/ev4wd-up): starts the whole vehicle (four wheels, or the wheels hosted in one
// process; allocator, plant, motion, recorder), waits for discovery (every service READY on ServiceStatus), sends
// RUN_START, waits until the recorder is DONE, stops every process by PID (SIGTERM, then SIGKILL after a
// timeout), reaps them and exits non-zero if any failed. The recorder writes OUT/summary.json, the same summary
// as ev4wd-sim; the launcher adds its own block ("launcher", and "realtime" in real-time mode). Logs per process
// in OUT/logs/. Fault injection: --kill-wheel W@T sends SIGKILL to wheel W's process at T s of the run
// (summary.json "fault_injection", docs/services.md). --attach: the services run already (systemd units, other
// hosts): the launcher starts and stops none of them, it only runs the barrier, RUN_START, the watchdogs and RUN_STOP,
// and completes the recorder's summary (docs/deploy.md).
//
// This file is the list of the run's phases; each is a function of the launch library (common/launch/run.hpp).
#include <exception>

#include "launch/options.hpp"
#include "launch/run.hpp"

int main(int argc, char** argv) {
  using namespace ev4wd;
  CLI::App app{"ev4wd-up: run one scenario on the distributed system (all services as processes over DDS)"};
  launch::LaunchOptions options;
  options.deploy_dir = EV4WD_DEPLOY_DIR;
  launch::add_launch_options(app, options);
  CLI11_PARSE(app, argc, argv);
  svc::setup_logging("ev4wd-up", options.service);
  if (options.hold_roudi) {
    return launch::hold_roudi(options);
  }
  if (!options.roudi_config_out.empty()) {
    return launch::write_roudi_config(options);
  }
  const dds::ShutdownSignal shutdown;

  launch::Run run(options);
  if (const int rc = launch::prepare(run); rc != 0) {
    return rc;
  }
  if (const int rc = launch::probe(run); rc != 0) {
    return rc;
  }
  try {
    launch::start(run);      // the processes (none attached)
    launch::barrier(run);    // 1. discovery
    launch::run_start(run);  // 2. RUN_START
    launch::watch(run);      // 3. until the recorder is done
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    run.rc = 1;
  }
  launch::stop(run);  // 4. RUN_STOP, everyone stopped by PID and reaped
  launch::merge(run);
  return launch::finish(run);
}

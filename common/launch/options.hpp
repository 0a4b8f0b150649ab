// ev4wd-launch's command line (deploy/ev4wd-up passes it on): the services' options it forwards, and its own.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "runtime/options.hpp"

namespace ev4wd::launch {

struct LaunchOptions {
  LaunchOptions() { service.domain_id = -1; }
  svc::ServiceOptions service;  ///< what every service is started with (domain -1: the launcher chooses)
  std::string out_dir = "out";
  bool hosted = false;       ///< --hosted-wheels: the four wheels in one process
  bool one_writer = false;   ///< with hosted: one keyed WheelState writer
  bool no_recorder = false;  ///< benchmark only: no recorder, no summary.json
  std::string bin_dir;       ///< where the service executables are (empty: next to the launcher)
  std::string dds_config;    ///< Cyclone XML (empty: $CYCLONEDDS_URI, else the deploy folder's default)
  double timeout_s = 0.0;    ///< 0: 900 s lockstep, duration + 60 s real time
  double stop_grace_s = 5.0;
  bool no_trace = false;
  bool print = false;
  int trace_every = 10;
  std::vector<std::string> kill_texts;  ///< --kill-wheel W@T, as given
  double hang_timeout_s = 0.2;
  double progress_timeout_s = 10.0;
  bool attach = false;
  std::string degraded_policy = "mz-first";
  std::string roudi_exe = "iox-roudi";
  std::string roudi_config_out;
  bool hold_roudi = false;
  std::vector<std::string> dds_rt_threads;  ///< empty: the services' default
  std::string allocator_wake = "timer";
  std::string deploy_dir;  ///< deploy/ of the source tree: the default Cyclone configurations
};

/// Adds every option of ev4wd-launch to `app`, with its checks; `o` holds the defaults.
void add_launch_options(CLI::App& app, LaunchOptions& o);

}  // namespace ev4wd::launch

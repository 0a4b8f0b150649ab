// The wheel service's own options, beside the ones every service shares (runtime/options.hpp): the wheels it hosts,
// the command modes its inverters accept, the real-time command timeout, one writer for every hosted wheel, and the
// statistics file.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace ev4wd::svc {

struct WheelOptions {
  std::string wheels;               ///< --wheel: fl, fr, rl or rr, or a comma list of them (required)
  int command_timeout_periods = 5;  ///< real time: periods without a fresh command before the safe ramp
  std::string stats_file;           ///< real time: latency and deadline statistics (JSON) at exit
  bool one_writer = false;          ///< hosted wheels: one keyed WheelState writer instead of one per wheel
  std::vector<std::string> modes{"torque", "voltage", "safe"};  ///< the command modes accepted
};

/// Adds the wheel service's options to `app` (bad values are refused at parse time).
void add_wheel_options(CLI::App& app, WheelOptions& w);

}  // namespace ev4wd::svc

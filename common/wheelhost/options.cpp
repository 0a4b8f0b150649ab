#include "wheelhost/options.hpp"

namespace ev4wd::svc {

void add_wheel_options(CLI::App& app, WheelOptions& w) {
  app.add_option("--command-modes", w.modes, "command modes this inverter accepts (others are dropped and counted)")
      ->check(CLI::IsMember({"torque", "voltage", "safe"}))
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--wheel", w.wheels, "fl, fr, rl or rr; a comma list hosts several wheels in this process")
      ->required();
  app.add_option("--command-timeout", w.command_timeout_periods,
                 "real time: control periods without a fresh command before the safe ramp to zero torque")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--one-writer", w.one_writer,
               "hosted wheels: one keyed WheelState writer (identity wheel=fl,fr,...) instead of one per wheel");
  app.add_option("--stats-file", w.stats_file, "real time: write latency and deadline statistics (JSON) at exit");
}

}  // namespace ev4wd::svc

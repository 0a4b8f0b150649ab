// The allocator's own options, beside the ones every service shares (runtime/options.hpp): the degraded-mode
// policy, what starts a real-time tick and how long it waits for the tick's wheel states, the files written at the
// end of the run, and --list.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace ev4wd::svc {

struct AllocatorOptions {
  std::string policy = "mz-first";  ///< --degraded-policy: mz-first, fx-first or proportional (docs/faults.md)
  std::string diagnostics_file;     ///< the strategy's run statistics (JSON) at the end
  std::string wheel_losses_file;    ///< real time: the wheels lost or left out, and when (JSON) at the end
  double input_wait_us = 400.0;     ///< real time: how long after its tick the wait for the tick's states lasts
  std::string wake = "timer";       ///< real time: timer or states (allocator/tick_wait.hpp)
  bool list = false;                ///< list the strategies, then exit
};

/// Adds the allocator's options to `app` (bad values are refused at parse time).
void add_allocator_options(CLI::App& app, AllocatorOptions& a);

}  // namespace ev4wd::svc

#include "allocator/options.hpp"

namespace ev4wd::svc {

void add_allocator_options(CLI::App& app, AllocatorOptions& a) {
  app.add_option("--degraded-policy", a.policy,
                 "what a demand the wheels cannot meet gives up first: mz-first (keep the yaw moment, lose speed), "
                 "fx-first or proportional (docs/faults.md)")
      ->check(CLI::IsMember({"mz-first", "fx-first", "proportional"}))
      ->capture_default_str();
  app.add_option("--diagnostics-file", a.diagnostics_file, "write the strategy's run statistics (JSON) at the end");
  app.add_option("--wheel-losses-file", a.wheel_losses_file,
                 "real time: write which wheels were lost or left out of the allocation, and when (JSON) at the end");
  app.add_option("--input-wait-us", a.input_wait_us,
                 "real time: how long after its tick the allocator waits for the wheel states of that tick")
      ->capture_default_str();
  app.add_option("--wake", a.wake,
                 "real time: what starts a tick: timer (the tick's timer, then a wait of up to --input-wait-us for "
                 "the four WheelStates) or states (the fourth WheelState of the tick, through a waitset)")
      ->check(CLI::IsMember({"timer", "states"}))
      ->capture_default_str();
  app.add_flag("--list", a.list, "list strategies, then exit");
}

}  // namespace ev4wd::svc

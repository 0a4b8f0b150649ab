#include "launch/options.hpp"

namespace ev4wd::launch {

void add_launch_options(CLI::App& app, LaunchOptions& o) {
  svc::ServiceOptions& s = o.service;
  app.add_option("--scenario", s.scenario, "built-in maneuver name or drive-cycle CSV")->capture_default_str();
  app.add_option("--strategy", s.strategy, "allocation strategy")->capture_default_str();
  app.add_option("--vehicle", s.vehicle, "vehicle preset or YAML file (default: the scenario's)");
  app.add_option("--out", o.out_dir, "output folder: summary.json, trace.csv, logs/")->capture_default_str();
  app.add_option("--mode", s.mode, "lockstep or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--duration", s.duration_s, "run only the first S seconds of the maneuver (0: all)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--hosted-wheels", o.hosted,
               "host the four wheels in one ev4wd-wheel process (one writer and identity per wheel; fast lockstep)");
  app.add_flag("--one-writer", o.one_writer,
               "with --hosted-wheels: one keyed WheelState writer for the four wheels (one packet per reader)");
  app.add_flag("--no-recorder", o.no_recorder,
               "benchmark only: run without the recorder (no summary.json; done when the plant is done)");
  app.add_option(
      "--domain", s.domain_id,
      "DDS domain id, 0..232 (default: the first of 100..199 from 100 + pid % 100 where no other system is live)");
  app.add_option("--dds-config", o.dds_config,
                 "Cyclone XML (default: $CYCLONEDDS_URI, else deploy/cyclonedds/single-host-batch.xml in lockstep, "
                 "single-host.xml in real time)");
  app.add_option("--secure", s.security_dir,
                 "DDS Security: run every process authenticated with the PKI in DIR (deploy/security/make-pki): "
                 "each gets only its role's permissions, unauthenticated participants are refused (docs/security.md)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--bin-dir", o.bin_dir, "where the service executables are (default: next to this one)");
  app.add_option("--timeout", o.timeout_s,
                 "give up after S seconds of run (default: 900 lockstep, duration+60 realtime)");
  app.add_option("--stop-grace", o.stop_grace_s, "seconds between SIGTERM and SIGKILL")->capture_default_str();
  app.add_option("--rt-priority", s.rt_priority, "real time: SCHED_FIFO priority for the services (when permitted)");
  app.add_option(
         "--dds-rt-priority", s.dds_rt_priority,
         "real time: SCHED_FIFO priority for every service's Cyclone DDS receive and delivery threads "
         "(recv, recvUC, recvMC, dq.user, and iox.listener on shared memory; the recorder's stay as they are; 0: "
         "none; default: --rt-priority's)")
      ->check(CLI::Range(0, 99));
  app.add_option("--dds-rt-threads", o.dds_rt_threads,
                 "real time: the Cyclone DDS threads --dds-rt-priority raises in every service (default: recv, "
                 "recvUC, recvMC, dq.user, iox.listener)")
      ->check(
          CLI::IsMember({"recv", "recvUC", "recvMC", "dq.user", "iox.listener", "dq.builtins", "tev", "gc", "lease"}))
      ->delimiter(',');
  app.add_option("--allocator-wake", o.allocator_wake,
                 "real time: what starts the allocator's tick: timer, or states (the fourth WheelState of the tick)")
      ->check(CLI::IsMember({"timer", "states"}))
      ->capture_default_str();
  app.add_option("--trace-every", o.trace_every, "recorder: keep one step in N in the trace")->capture_default_str();
  app.add_flag("--no-trace", o.no_trace, "recorder: write no trace");
  app.add_flag("--print", o.print, "print summary.json at the end");
  app.add_option("--log-level", s.log_level, "for every process")->capture_default_str();
  app.add_option("--option", s.strategy_options, "strategy option KEY=VALUE, repeatable (as ev4wd-sim --option)");
  app.add_option("--map", s.map_path, "optref map file for strategies that use one (as ev4wd-sim --map)");
  app.add_option("--d-axis", s.d_axis, "wheel FOC d-axis policy: zero or loss-min (as ev4wd-sim --d-axis)")
      ->check(CLI::IsMember({"zero", "loss-min"}))
      ->capture_default_str();
  app.add_option("--kill-wheel", o.kill_texts,
                 "fault injection: SIGKILL to wheel W's process at T s of the run (W@T, e.g. rl@2.0; repeatable; "
                 "separate wheel processes only). Real time: the run goes on over the wheels left; lockstep: a run "
                 "fault");
  app.add_option("--degraded-policy", o.degraded_policy,
                 "allocator: what a demand the wheels left cannot meet gives up first (mz-first, fx-first, "
                 "proportional; docs/faults.md)")
      ->check(CLI::IsMember({"mz-first", "fx-first", "proportional"}))
      ->capture_default_str();
  app.add_option(
         "--hang-timeout", o.hang_timeout_s,
         "real time: a service whose ServiceStatus heartbeat (every 50 ms) is silent this long while its process "
         "is stopped, or 5x this long in any state, is hung: the run ends with that reason (wheels: the "
         "allocator reallocates, the run goes on)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--progress-timeout", o.progress_timeout_s,
                 "lockstep: no step completed by any service for this long is a run FAULT naming what each service "
                 "waits for")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--attach", o.attach,
               "run the services that are already running (systemd units, other hosts; started without --run-id): "
               "start none and stop none, only the barrier, RUN_START, the watchdogs and RUN_STOP. Needs --domain, "
               "the services' scenario, strategy, mode and duration, and --out where their recorder writes "
               "(docs/deploy.md)");
  app.add_option("--transport", s.transport,
                 "DDS transport of the services: udp, or shm (shared memory through iceoryx: starts iox-roudi with a "
                 "memory configuration generated for the system, or uses the one running; udp with a warning if "
                 "RouDi cannot start or --secure is given; docs/dds.md, \"Transport\")")
      ->check(CLI::IsMember({"udp", "shm"}))
      ->capture_default_str();
  app.add_option("--roudi", o.roudi_exe, "shm: the RouDi executable to start when none runs (Debian package iceoryx)")
      ->capture_default_str();
  app.add_option("--roudi-config", o.roudi_config_out,
                 "write the RouDi memory configuration for shm (iox-roudi -c FILE; deploy/iceoryx/roudi.toml) to FILE "
                 "and exit");
  app.add_flag("--hold-roudi", o.hold_roudi,
               "start or find RouDi as for --transport shm, hold the lease until SIGINT / SIGTERM, then release it "
               "(benchmarks: ddsperf and several runs over one RouDi)");
}

}  // namespace ev4wd::launch

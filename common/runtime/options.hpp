// Options every service takes (command line or --config file), the scenario setup they all derive from the same
// names, and logging to console and file.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/sim_config.hpp"

namespace ev4wd::svc {

struct ServiceOptions {
  int domain_id = 0;
  std::uint64_t run_id = 0;  ///< the launcher's run id (0: take the first RUN_START's); other runs' samples are ignored
  std::string mode = "lockstep";  ///< lockstep | realtime
  std::string scenario = "nedc";
  std::string strategy = "even";  ///< the allocator's; the recorder writes it into summary.json
  std::string vehicle;            ///< preset or YAML file; empty: the scenario's own
  double duration_s = 0.0;        ///< 0: the whole maneuver
  double period_s = 1e-3;         ///< control period
  int wheel_processes = 4;        ///< how many processes host the wheels (4 or 1): discovery expectations
  int wheel_writers = 4;          ///< WheelState writers in the system: 4, or 1 (hosted wheels, one writer)
  bool recorder = true;           ///< whether a recorder takes part (discovery expectations)
  std::string log_file;           ///< empty: console only
  std::string log_level = "info";
  int rt_priority = 0;    ///< real time: SCHED_FIFO priority (0: do not ask)
  int cpu = -1;           ///< real time: pin the loop thread to this CPU (-1: do not)
  double phase_us = 0.0;  ///< real time: offset of this service's tick within the period
  /// real time: SCHED_FIFO priority for Cyclone's threads in dds_rt_threads (0: leave them; -1: rt_priority's)
  int dds_rt_priority = -1;
  /// Cyclone threads to raise: its receive threads, its delivery queue and, on shared memory, iceoryx's listener
  /// (named iox.listener by dds::make_participant), through which every sample arrives there
  std::vector<std::string> dds_rt_threads{"recv", "recvUC", "recvMC", "dq.user", "iox.listener"};
  std::string rt_report_file;  ///< real time: scheduling, resource usage and loop budget (JSON) at the end
  std::vector<std::string> strategy_options;  ///< KEY=VALUE, as ev4wd-sim --option
  std::string map_path;                       ///< optref map for strategies that use one (map-opt), as ev4wd-sim --map
  std::string d_axis = "zero";                ///< wheel FOC d-axis policy, as ev4wd-sim --d-axis
  std::string security_dir;       ///< DDS Security PKI (deploy/security/make-pki); empty: an unsecured participant
  std::string transport = "udp";  ///< udp | shm (Cyclone over iceoryx; udp if no RouDi answers or secured)
};

/// The largest DDS domain id Cyclone DDS accepts: the RTPS port mapping (7400 + 250 d + ...) must stay below 65536.
inline constexpr int kMaxDomainId = 232;

/// Throws std::invalid_argument naming `id` and the range 0..kMaxDomainId if Cyclone DDS would refuse it.
void check_domain_id(int id);

/// check_domain_id as a CLI11 validator (for --domain): refuses a non-integer or an id out of range.
CLI::Validator domain_id_validator();

/// Adds the common options (and --config FILE, TOML/INI as CLI11 reads it) to `app`. Values are checked as they are
/// parsed: --domain (0..232), --duration (finite, >= 0), the ranges of the others.
void add_common_options(CLI::App& app, ServiceOptions& o);

/// Console + file sinks, pattern with the service name. Call after parsing.
void setup_logging(const std::string& name, const ServiceOptions& o);

/// The simulation config every component is built from (same names -> same numbers in every process).
SimConfig make_sim_config(const ServiceOptions& o);

[[nodiscard]] inline bool lockstep(const ServiceOptions& o) {
  return o.mode == "lockstep";
}

[[nodiscard]] inline std::uint64_t steps_total(const SimConfig& c) {
  return static_cast<std::uint64_t>(std::llround(c.maneuver.duration_s / c.ts_s));
}

}  // namespace ev4wd::svc

// What ev4wd-chaos watches: on DDS, the run (RunControl), the services (ServiceStatus: PIDs, new processes, FAULT
// and DONE), the allocator's view of the wheels (AllocatorStatus: exclusion and readmission) and the wheels' own
// (WheelState: self-reported faults, safe state, zero torque); in /proc, every process's memory and descriptors
// (resources.csv) and its disappearance. Each observation is a line of the fault log.
#pragma once

#include <fstream>
#include <string>

#include "state.hpp"

namespace ev4wd::chaos {

class Observers {
 public:
  Observers(CampaignState& state, int domain);
  /// Takes every sample waiting on the four topics.
  void poll(int64_t now);

  [[nodiscard]] std::uint64_t allocator_samples() const { return allocator_samples_; }
  /// The last AllocatorStatus seen (step, stamp), or null.
  [[nodiscard]] nlohmann::json allocator_last_status() const;

 private:
  void take_run_control(int64_t now);
  void take_service_status(int64_t now);
  void take_allocator_status();
  void take_wheel_states();

  CampaignState& st_;
  dds::Participant participant_;
  dds::Topic<ev4wd_RunControl> run_topic_;
  dds::Topic<ev4wd_ServiceStatus> status_topic_;
  dds::Topic<ev4wd_AllocatorStatus> as_topic_;
  dds::Topic<ev4wd_WheelState> ws_topic_;
  dds::Reader<ev4wd_RunControl> run_reader_;
  dds::Reader<ev4wd_ServiceStatus> status_reader_;
  dds::Reader<ev4wd_AllocatorStatus> as_reader_;
  dds::Reader<ev4wd_WheelState> ws_reader_;
  std::uint32_t prev_mask_ = 0xFU;
  bool have_as_ = false;
  ev4wd_AllocatorStatus last_as_{};
  std::uint64_t allocator_samples_ = 0;
  PerWheel<std::uint32_t> prev_health_{};
  PerWheel<bool> stale_{};
  PerWheel<bool> zero_logged_{};
};

/// Every tracked process's RSS and descriptors, each `interval` (OUT/resources.csv), and its disappearance.
class ResourceSampler {
 public:
  ResourceSampler(CampaignState& state, const std::string& csv_path);
  void sample(int64_t now);

 private:
  CampaignState& st_;
  std::ofstream csv_;
};

/// The 1-minute load average (/proc/loadavg): what else the machine was doing.
double load_average();

}  // namespace ev4wd::chaos

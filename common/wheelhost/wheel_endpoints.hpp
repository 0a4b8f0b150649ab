// A wheel process's DDS endpoints (ev4wd-wheel): VehicleState in (the wheel speed each step integrates at) and, per
// hosted wheel, its command reader and its state writer (HostedWheel): its own writer with the wheel's identity, or
// one keyed writer for every hosted wheel (--one-writer: the states of a step travel in one packet per reader); what
// discovery has matched (the start barrier) and what it still lacks (the start-up log).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "runtime/shell.hpp"
#include "wheelhost/hosted_wheel.hpp"
#include "wheelhost/wheel_host.hpp"

namespace ev4wd::svc {

struct WheelEndpoints {
  /// The endpoints of every wheel `host` hosts (it must outlive this object).
  WheelEndpoints(ServiceShell& shell, WheelHost& host, bool one_writer);

  /// The plant's VehicleState writer, and per hosted wheel the allocator's command writer and its state's readers:
  /// the allocator, the plant and (o.recorder) the recorder. Matched endpoints only (leases flap under load).
  [[nodiscard]] bool matched(const ServiceOptions& o) const;
  /// What is not matched yet, e.g. " VehicleState writer (plant); WheelState fl readers: 1 of 3 (allocator, plant,
  /// recorder);" ("nothing" if all is).
  [[nodiscard]] std::string pending(const ServiceOptions& o) const;

  /// Sends what each hosted wheel's state writer has batched (one packet per reader with batched writes).
  void flush_states();
  /// `listener` on every hosted wheel's command reader (the VehicleState reader is the caller's).
  void attach_commands(const dds::DataListener& listener) const;
  void detach_commands() const;

  dds::Topic<ev4wd_WheelState> ws_topic;
  dds::Topic<ev4wd_VehicleState> vs_topic;
  dds::Reader<ev4wd_VehicleState> vs_reader;
  dds::Writer<ev4wd_WheelState> shared_writer;  ///< --one-writer: every hosted wheel's states
  std::vector<std::unique_ptr<HostedWheel>> wheels;
};

}  // namespace ev4wd::svc

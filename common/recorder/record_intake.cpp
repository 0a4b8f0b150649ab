#include "recorder/record_intake.hpp"

namespace ev4wd::svc {

namespace {

/// Every sample `reader` holds into `a`.
template <typename T>
void drain_reader(dds::Reader<T>& reader, RecordAssembler& a) {
  T s{};
  while (reader.take_one(s) == 1) {
    feed(a, s);
  }
}

}  // namespace

RecordAssemblerConfig assembler_config(const SimConfig& cfg, bool realtime) {
  RecordAssemblerConfig c;
  c.steps = steps_total(cfg);
  c.ts_s = cfg.ts_s;
  c.mu = cfg.maneuver.mu;
  if (realtime) {
    c.balance_tolerance = kRealtimeBalanceTolerance;
  }
  return c;
}

dds::QosSpec keep_all(dds::TopicKind kind, dds::Clock clock) {
  dds::QosSpec s = dds::qos_spec(kind, clock);
  s.history_depth = 0;  // KEEP_ALL
  s.deadline_ns = DDS_INFINITY;
  s.liveliness_lease_ns = DDS_INFINITY;  // request <= offer: matches every writer's lease
  return s;
}

RecordIntake::RecordIntake(ServiceShell& shell, bool realtime, dds_on_data_available_fn on_data, void* arg)
    : realtime_(realtime),
      vs_topic_(shell.participant(), shell.clock()),
      md_topic_(shell.participant(), shell.clock()),
      ws_topic_(shell.participant(), shell.clock()),
      as_topic_(shell.participant(), shell.clock()),
      ps_topic_(shell.participant(), shell.clock()),
      vs_reader_(shell.participant(), vs_topic_, keep_all(dds::TopicKind::kVehicleState, shell.clock())),
      md_reader_(shell.participant(), md_topic_, keep_all(dds::TopicKind::kMotionDemand, shell.clock())),
      ws_reader_(shell.participant(), ws_topic_, keep_all(dds::TopicKind::kWheelState, shell.clock())),
      as_reader_(shell.participant(), as_topic_, keep_all(dds::TopicKind::kAllocatorStatus, shell.clock())),
      ps_reader_(shell.participant(), ps_topic_, keep_all(dds::TopicKind::kPlantStep, shell.clock())),
      ws_writers_(ws_reader_),
      monitor_(ws_reader_, on_data, arg),
      liveliness_(monitor_) {}

bool RecordIntake::matched(const ServiceOptions& o) const {
  return vs_reader_.matched_writers() >= 1 && md_reader_.matched_writers() >= 1 &&
         ws_reader_.matched_writers() >= o.wheel_writers && as_reader_.matched_writers() >= 1 &&
         ps_reader_.matched_writers() >= 1;
}

// Real time: a stall of this process (no drain for 10 slices, 50 ms; a live system sends samples every period and
// the recorder drains every 5 ms) expired the leases it watches in its own view.
void RecordIntake::drain(RecordAssembler& a) {
  const std::uint32_t seen_live = liveliness_.mask();  // read before the clock: a stop between is this drain's gap
  std::uint32_t live = seen_live;
  if (realtime_) {
    const std::int64_t now = now_ns();
    if (stall_.tick(a.next_step(), now, now)) {
      stall_log_.log(stall_.last(), " (the steps it was recording); the wheels' liveliness inside it is its own");
    }
    live = stall_.mask_own_lapses(seen_live, now);
  }
  if (live != last_live_) {
    spdlog::info("wheels with an alive WheelState writer: {} (was {})", wheel_list(live), wheel_list(last_live_));
    last_live_ = live;
  }
  a.set_live_mask(live);
  drain_reader(vs_reader_, a);
  drain_reader(md_reader_, a);
  drain_reader(as_reader_, a);
  drain_reader(ps_reader_, a);
  ev4wd_WheelState ws{};
  dds_sample_info_t info{};
  while (ws_reader_.take_one(ws, &info) == 1) {
    feed(a, ws, info.publication_handle, [&] { return ws_writers_.speaks_for(info.publication_handle, ws.wheel); });
  }
  a.emit_ready();
}

}  // namespace ev4wd::svc

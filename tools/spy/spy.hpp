// ev4wd-spy's observer: readers only (never a writer), QoS that cannot hold back a writer, and what it makes of
// the samples: the last valid sample per stream, sample rates, step gaps and invalid samples per interval, each
// service's state and liveliness, each wheel's liveliness. The report is a JSON object; render_text() draws the
// same object as a plain-text block. See docs/spy.md.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/types.hpp"
#include "dds/all.hpp"
#include "discovery.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::spy {

/// What the spy can subscribe to (`--topics`): one group per topic (wheel-command: the four per-wheel topics).
enum class Group { kStatus, kRun, kWheelState, kWheelCommand, kVehicle, kDemand, kAllocator, kPlantStep };
inline constexpr std::size_t kGroups = 8;
inline constexpr std::array<std::string_view, kGroups> kGroupNames{"status",  "run",    "wheel-state", "wheel-command",
                                                                   "vehicle", "demand", "allocator",   "plant-step"};

/// Which groups are on; the default is every group but plant-step (the recorder's ledger topic, nothing to watch).
struct Groups {
  std::array<bool, kGroups> on{true, true, true, true, true, true, true, false};
  [[nodiscard]] bool has(Group g) const { return on[static_cast<std::size_t>(g)]; }
  [[nodiscard]] std::vector<std::string> names() const;
};

/// "status,wheel-state" (or "all") -> groups; throws std::invalid_argument naming the bad entry and the valid ones.
Groups parse_groups(const std::vector<std::string>& entries);

/// The groups of `groups` whose topic (one of them, for wheel-command) and type names match `filters`.
Groups filter_groups(const Groups& groups, const Filters& filters);

/// Bit masks decoded by name (alloc/status_bits.hpp: the names of summary.json); unknown bits as "bit N", a
/// derated wheel's percentage not as bits. Empty vector: no bit set.
std::vector<std::string> alloc_status_names(std::uint32_t status);
std::vector<std::string> wheel_health_names(std::uint32_t health);
/// "a|b|c", or `none` for an empty list.
std::string join_names(const std::vector<std::string>& names, std::string_view none = "ok");

std::string role_name(ev4wd_ServiceRole role);
std::string state_name(ev4wd_ServiceState state);
std::string command_name(ev4wd_RunCommand command);
std::string clock_name(ev4wd_ClockMode clock);
std::string mode_name(ev4wd_CommandMode mode);

/// A writer's liveliness as the spy reports it: "alive"; "lost" (still matched, its lease expired: the process
/// was killed or hangs; after the 10 s participant lease it becomes "gone"); "gone" (unmatched: it left).
std::string liveliness_name(const dds::WriterInfo& writer);

/// Per wheel from a WriterMonitor snapshot of WheelState writers (identity "wheel=fl" or "wheel=fl,fr,rl,rr"):
/// alive if one of its writers is alive, lost if none is but one is still matched, gone if it had a writer.
struct WheelLiveness {
  std::uint32_t alive = 0;
  std::uint32_t lost = 0;
  std::uint32_t known = 0;  // some writer (alive or not) names the wheel
};
WheelLiveness wheel_liveness(std::span<const dds::WriterInfo> writers);

/// The reader QoS of the spy for a topic of the table (dds/qos.cpp), chosen so that the spy never holds a writer:
/// - per-step topics (WheelCommand, WheelState, VehicleState, MotionDemand, AllocatorStatus, PlantStep): best
///   effort (a best-effort reader matches a reliable writer, never acknowledges, never asks for a retransmit: a
///   spy that lags, or is stopped, costs the writers nothing beyond the one packet per sample, and the deep writer
///   histories of the recorded topics are never kept for it), keep-last kObserverDepth per instance (a slow poll
///   overwrites the oldest samples, which shows up as a step gap in the spy's own report, never upstream);
/// - RunControl and ServiceStatus: reliable and transient-local like their writers (a spy started late sees every
///   service's last state and the last command); their writers keep one sample per instance, so an
///   unacknowledged spy can never make them block;
/// - deadline and liveliness lease requested infinite: compatible with every offer, lockstep or real time.
dds::QosSpec observer_spec(dds::TopicKind kind);
inline constexpr std::int32_t kObserverDepth = 1000;
inline constexpr std::int32_t kObserverControlDepth = 8;

/// Step sequence of one stream (a topic, or one instance of a keyed topic): samples, gaps, steps lost, invalid.
struct StreamCounts {
  std::uint64_t samples = 0;    // valid samples
  std::uint64_t gaps = 0;       // times the step jumped forward by more than one
  std::uint64_t lost = 0;       // steps missing in those jumps
  std::uint64_t backwards = 0;  // a step not after the previous one (a new run, a restarted writer, a repeat)
  std::uint64_t invalid = 0;    // samples with a non-finite field or an index out of range: counted, not shown
  StreamCounts& operator+=(const StreamCounts& o);
};

class StepStream {
 public:
  void valid(std::uint64_t step, int64_t now_ns) noexcept;
  void invalid(int64_t now_ns) noexcept;
  /// Counts since the last call (and resets them).
  StreamCounts take_interval() noexcept;
  [[nodiscard]] const StreamCounts& interval() const noexcept { return interval_; }
  [[nodiscard]] const StreamCounts& total() const noexcept { return total_; }
  [[nodiscard]] bool seen() const noexcept { return seen_; }
  [[nodiscard]] std::uint64_t last_step() const noexcept { return last_step_; }
  /// The first step received (0 if none yet): with --subscribe always, step 0 of a run.
  [[nodiscard]] std::uint64_t first_step() const noexcept { return first_step_; }
  [[nodiscard]] int64_t last_rx_ns() const noexcept { return last_rx_ns_; }

 private:
  bool seen_ = false;
  std::uint64_t last_step_ = 0;
  std::uint64_t first_step_ = 0;
  int64_t last_rx_ns_ = 0;
  StreamCounts interval_{};
  StreamCounts total_{};
};

/// When the spy has readers on the per-step topics (`--subscribe`):
/// - kRun (default): only while a run is started, from RUN_START to RUN_STOP (or until the launcher is gone). The
///   services' start barriers count matched readers ("at least N"): a spy reader present during discovery could
///   stand in for a peer not yet matched, and a service could go READY before, e.g., the recorder is matched.
///   The spy joins after the barrier and leaves before the next one. ServiceStatus and RunControl are always read.
/// - kAlways (default): from the start, so that step 0 is seen. Safe for the start barriers because they count
///   only reliable readers (Writer::matched_peer_readers) and the spy's per-step readers are best effort.
enum class Subscribe { kRun, kAlways };

class Spy {
 public:
  /// Creates the readers of `groups` on `participant` (throws dds::DdsError on a setup failure). `participant`
  /// must outlive the spy. Without the run group, kRun cannot follow runs: it subscribes at once.
  Spy(const dds::Participant& participant, const Groups& groups, Subscribe subscribe = Subscribe::kRun);

  /// Takes every sample waiting in every reader. Never throws; a bad sample is counted and dropped.
  void poll(int64_t now_ns) noexcept;

  /// The report of the interval that ends now (t_s since start, interval_s its length); resets the interval
  /// counters. `final`: the last report (end of --duration, or a signal).
  nlohmann::json report(int64_t now_ns, double t_s, double interval_s, bool final);

 private:
  struct ServiceSeen {
    ev4wd_ServiceStatus last{};
    dds_instance_handle_t publication = 0;
    std::uint64_t updates = 0;  // this interval
  };

  void subscribe_per_step();
  void unsubscribe_per_step() noexcept;
  nlohmann::json services_json();
  nlohmann::json wheels_json(int64_t now_ns);
  static nlohmann::json topic_json(const StreamCounts& interval, const StreamCounts& total, dds_return_t writers,
                                   double interval_s);
  /// Writers of the reader's topic that do not match it for their QoS (requested-incompatible status), e.g. a
  /// volatile ServiceStatus writer against the spy's transient-local reader: count and last policy.
  static void add_incompatible(nlohmann::json& topic, dds_entity_t reader);

  const dds::Participant& participant_;
  Groups groups_;
  bool follow_runs_;
  bool subscribed_ = false;
  std::uint64_t subscriptions_ = 0;
  std::uint64_t subscribe_errors_ = 0;
  dds::Topic<ev4wd_ServiceStatus> status_topic_;
  dds::Topic<ev4wd_RunControl> run_topic_;
  dds::Topic<ev4wd_WheelState> ws_topic_;
  std::array<dds::Topic<ev4wd_WheelCommand>, kWheels> cmd_topics_;
  dds::Topic<ev4wd_VehicleState> vs_topic_;
  dds::Topic<ev4wd_MotionDemand> md_topic_;
  dds::Topic<ev4wd_AllocatorStatus> as_topic_;
  dds::Topic<ev4wd_PlantStep> ps_topic_;

  dds::Reader<ev4wd_ServiceStatus> status_reader_;
  dds::Reader<ev4wd_RunControl> run_reader_;
  dds::Reader<ev4wd_WheelState> ws_reader_;
  std::array<dds::Reader<ev4wd_WheelCommand>, kWheels> cmd_readers_;
  dds::Reader<ev4wd_VehicleState> vs_reader_;
  dds::Reader<ev4wd_MotionDemand> md_reader_;
  dds::Reader<ev4wd_AllocatorStatus> as_reader_;
  dds::Reader<ev4wd_PlantStep> ps_reader_;
  // After the readers: destroyed first (a monitor removes its listener from its reader).
  std::optional<dds::WriterMonitor> ws_monitor_;
  std::optional<dds::WriterMonitor> status_monitor_;

  // Last valid samples and their streams.
  std::map<std::string, ServiceSeen> services_;
  StreamCounts status_counts_{}, status_total_{};
  static constexpr std::size_t kRunSeenMax = 64;
  std::vector<ev4wd_RunControl> run_seen_;  // this interval (at most kRunSeenMax)
  std::optional<ev4wd_RunControl> run_last_;
  StreamCounts run_counts_{}, run_total_{};
  std::array<std::optional<ev4wd_WheelState>, kWheels> ws_last_{};
  std::array<StepStream, kWheels> ws_streams_{};
  std::uint64_t ws_invalid_unknown_ = 0;  // invalid WheelState with a wheel index out of range (no stream)
  std::array<std::optional<ev4wd_WheelCommand>, kWheels> cmd_last_{};
  std::array<StepStream, kWheels> cmd_streams_{};
  std::uint32_t ever_alive_ = 0;  // wheels whose WheelState writer was alive at some report
  std::optional<ev4wd_VehicleState> vs_last_;
  StepStream vs_stream_;
  std::optional<ev4wd_MotionDemand> md_last_;
  StepStream md_stream_;
  std::optional<ev4wd_AllocatorStatus> as_last_;
  StepStream as_stream_;
  std::uint32_t as_status_seen_ = 0;  // OR of the statuses of the interval
  double as_solve_max_us_ = 0.0;      // of the interval
  StepStream ps_stream_;
  std::uint64_t take_errors_ = 0;
  std::uint64_t report_ = 0;
};

/// The report as a plain-text block (one line per service, wheel and topic), ending with a newline.
std::string render_text(const nlohmann::json& report);

}  // namespace ev4wd::spy

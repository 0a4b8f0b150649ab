// What hz and bw share: best-effort readers of every topic matching the filters (created as writers appear,
// types from type lookup), and per topic and interval the samples, bytes, inter-arrival times and samples lost
// (the reader's SAMPLE_LOST status: sequence-number gaps seen by the spy). Intervals are taken per writer from
// the samples' source timestamps (the writer's clock): the spy's own arrival times are quantised by its 5 ms
// polling loop, and a topic with several writers (WheelState: four) interleaves them.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "any_reader.hpp"
#include "cli.hpp"

namespace ev4wd::spy {

struct RateCounts {
  std::uint64_t samples = 0;
  std::uint64_t bytes = 0;
  std::uint64_t size_min = 0;
  std::uint64_t size_max = 0;
  double gap_min_s = 0.0;  // intervals between a writer's samples, by their source timestamps
  double gap_max_s = 0.0;
  double gap_sum_s = 0.0;
  double gap_sum2_s2 = 0.0;
  std::uint64_t gaps = 0;
  std::uint32_t lost = 0;  // samples the writers sent that the spy did not receive (sequence gaps)
  void add(std::size_t size, double t_s, double last_t_s, bool has_last);
  /// rate_hz, mean/min/max/std of the inter-arrival times, bytes_per_s, sizes, lost.
  [[nodiscard]] nlohmann::json json(double interval_s) const;
};

class RateMeter {
 public:
  RateMeter(Session& session, std::string topic, double lookup_s);
  /// Discovers, subscribes new topics, takes every sample. Never throws.
  void poll();
  /// Per topic: the interval's counts (then reset), plus notes on topics that cannot be read.
  nlohmann::json report(double interval_s);

 private:
  struct Stream {
    std::unique_ptr<AnyReader> reader;
    RateCounts counts;
    std::map<dds_instance_handle_t, dds_time_t> last_stamp;  // per writer (publication handle)
    std::uint32_t lost_total = 0;
  };
  Session& session_;
  std::string topic_;  // exact topic (positional), or empty: the filters decide
  double lookup_s_;
  Discovery discovery_;
  std::map<std::string, Stream> streams_;
  std::map<std::string, std::string> unreadable_;
  std::vector<AnyReader::Received> batch_;
};

/// Runs hz or bw: the common loop (interval reports until --duration or a signal).
int run_meter(int argc, char** argv, bool bandwidth);

}  // namespace ev4wd::spy

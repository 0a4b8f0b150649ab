#include "wheelhost/hosted_wheel.hpp"

#include <algorithm>
#include <cstdio>
#include <string_view>

namespace ev4wd::svc {

bool HostedWheel::from_allocator(dds_instance_handle_t publication) {
  for (std::size_t i = 0; i < n_writers; ++i) {
    if (writers[i].first == publication) {
      return writers[i].second;
    }
  }
  bool is_allocator = false;
  if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(cmd_reader.handle(), publication)) {
    void* ud = nullptr;
    std::size_t sz = 0;
    if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &ud, &sz) && ud != nullptr) {
      is_allocator = std::string_view(static_cast<const char*>(ud), sz) == "allocator";
      dds_free(ud);
    }
    dds_builtintopic_free_endpoint(ep);
  }
  if (n_writers < writers.size()) {
    writers[n_writers++] = {publication, is_allocator};
  }
  return is_allocator;
}

dds::QosSpec HostedWheel::command_reader_spec(dds::Clock clock) {
  dds::QosSpec q = dds::qos_spec(dds::TopicKind::kWheelCommand, clock);
  if (dds::process_transport() == dds::Transport::kShm) {
    q.history_depth = kShmCommandDepth;
    return q;
  }
  q.history_depth = 0;
  q.max_samples = kCommandQueue;
  return q;
}

void log_wheel_summary(const std::vector<std::unique_ptr<HostedWheel>>& wheels, std::uint64_t steps) {
  for (const auto& h : wheels) {
    const CommandIntake& in = h->intake;
    const LatencyStats::Summary s = in.latency.summary();
    spdlog::info(
        "wheel {} real time: loop latency p50 {:.1f} us, p99 {:.1f} us, p99.9 {:.1f} us, max {:.1f} us "
        "over {} commands; deadline misses {} of {} steps ({:.3f} %); {} steps in safe state (stale)",
        kWheelNames[h->w], s.p50, s.p99, s.p999, s.max, s.n, in.deadline_misses, steps,
        100.0 * in.deadline_misses / static_cast<double>(std::max<std::uint64_t>(steps, 1)), in.stale_steps);
  }
}

void write_wheel_stats(const std::string& path, const std::vector<std::unique_ptr<HostedWheel>>& wheels,
                       std::uint64_t steps) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    spdlog::error("cannot write {}", path);
    return;
  }
  std::fprintf(f, "{\n");
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const auto& h = wheels[i];
    const CommandIntake& in = h->intake;
    const LatencyStats::Summary s = in.latency.summary();
    dds_sample_rejected_status_t rej{};
    dds_sample_lost_status_t lost{};
    static_cast<void>(dds_get_sample_rejected_status(h->cmd_reader.handle(), &rej));
    static_cast<void>(dds_get_sample_lost_status(h->cmd_reader.handle(), &lost));
    std::fprintf(f,
                 "  \"%s\": {\"latency_us\": {\"p50\": %.3f, \"p99\": %.3f, \"p999\": %.3f, \"max\": %.3f, "
                 "\"mean\": %.3f, \"n\": %llu}, \"deadline_misses\": %u, \"steps\": %llu, \"stale_steps\": %llu, "
                 "\"rejected_samples\": %u, \"commands\": {\"taken\": %llu, \"not_from_allocator\": %llu, "
                 "\"overwritten\": %llu, \"refused_by_dds\": %u, \"lost_in_transport\": %u}}%s\n",
                 std::string(kWheelNames[h->w]).c_str(), s.p50, s.p99, s.p999, s.max, s.mean,
                 static_cast<unsigned long long>(s.n), in.deadline_misses, static_cast<unsigned long long>(steps),
                 static_cast<unsigned long long>(in.stale_steps), in.rejected,
                 static_cast<unsigned long long>(in.taken), static_cast<unsigned long long>(in.foreign),
                 static_cast<unsigned long long>(in.overwritten), rej.total_count, lost.total_count,
                 i + 1 < wheels.size() ? "," : "");
  }
  std::fprintf(f, "}\n");
  std::fclose(f);
}

}  // namespace ev4wd::svc

#include "rate.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <thread>

namespace ev4wd::spy {

void RateCounts::add(std::size_t size, double t_s, double last_t_s, bool has_last) {
  const auto sz = static_cast<std::uint64_t>(size);
  size_min = samples == 0 ? sz : std::min(size_min, sz);
  size_max = std::max(size_max, sz);
  ++samples;
  bytes += sz;
  if (has_last) {
    const double g = t_s - last_t_s;
    gap_min_s = gaps == 0 ? g : std::min(gap_min_s, g);
    gap_max_s = std::max(gap_max_s, g);
    gap_sum_s += g;
    gap_sum2_s2 += g * g;
    ++gaps;
  }
}

nlohmann::json RateCounts::json(double interval_s) const {
  const double mean = gaps > 0 ? gap_sum_s / static_cast<double>(gaps) : 0.0;
  const double var = gaps > 0 ? std::max(0.0, gap_sum2_s2 / static_cast<double>(gaps) - mean * mean) : 0.0;
  nlohmann::json j{{"samples", samples},
                   {"rate_hz", interval_s > 0.0 ? static_cast<double>(samples) / interval_s : 0.0},
                   {"bytes", bytes},
                   {"bytes_per_s", interval_s > 0.0 ? static_cast<double>(bytes) / interval_s : 0.0},
                   {"size_mean", samples > 0 ? static_cast<double>(bytes) / static_cast<double>(samples) : 0.0},
                   {"size_min", size_min},
                   {"size_max", size_max},
                   {"lost", lost}};
  if (gaps > 0) {
    j["interval_mean_s"] = mean;
    j["interval_min_s"] = gap_min_s;
    j["interval_max_s"] = gap_max_s;
    j["interval_std_s"] = std::sqrt(var);
  }
  return j;
}

RateMeter::RateMeter(Session& session, std::string topic, double lookup_s)
    : session_(session), topic_(std::move(topic)), lookup_s_(lookup_s), discovery_(session.participant()) {}

void RateMeter::poll() {
  try {
    std::vector<DiscoveryEvent> changes;
    discovery_.poll(changes);
    for (const auto& c : changes) {
      if (c.event != "writer_appeared") {
        continue;
      }
      const std::string t = c.detail["topic"].get<std::string>();
      if ((!topic_.empty() && t != topic_) || streams_.contains(t) ||
          !session_.filters().match(t, c.detail["type"].get<std::string>())) {
        continue;
      }
      bool any = false;
      const EndpointInfo* src = type_source(discovery_, t, session_.filters(), any);
      if (src == nullptr) {
        if (any) {
          unreadable_[t] = "its writers offer no type information";
        }
        continue;
      }
      AnyReaderOptions o;
      o.lookup_timeout_ns = static_cast<dds_duration_t>(lookup_s_ * 1e9);
      try {
        streams_[t].reader = std::make_unique<AnyReader>(session_.participant(), *src, o);
        unreadable_.erase(t);
      } catch (const std::exception& e) {
        streams_.erase(t);
        unreadable_[t] = e.what();
      }
    }
    for (auto& [t, s] : streams_) {
      while (s.reader->take(batch_) > 0) {
        for (const auto& rx : batch_) {
          const auto it = s.last_stamp.find(rx.info.publication_handle);
          const double stamp_s = static_cast<double>(rx.info.source_timestamp) * 1e-9;
          const bool has_last = it != s.last_stamp.end();
          s.counts.add(rx.bytes.size(), stamp_s, has_last ? static_cast<double>(it->second) * 1e-9 : 0.0, has_last);
          s.last_stamp[rx.info.publication_handle] = rx.info.source_timestamp;
        }
      }
      dds_sample_lost_status_t sl{};
      if (dds_get_sample_lost_status(s.reader->reader(), &sl) == DDS_RETCODE_OK) {
        s.counts.lost += sl.total_count - s.lost_total;
        s.lost_total = sl.total_count;
      }
    }
  } catch (const std::exception&) {
    // An allocation failure: the next poll goes on.
  }
}

nlohmann::json RateMeter::report(double interval_s) {
  nlohmann::json topics = nlohmann::json::object();
  for (auto& [t, s] : streams_) {
    topics[t] = s.counts.json(interval_s);
    topics[t]["type"] = s.reader->type_name();
    s.counts = RateCounts{};
  }
  return {{"interval_s", interval_s}, {"topics", topics}, {"unreadable", unreadable_}};
}

int run_meter(int argc, char** argv, bool bandwidth) {
  Command app{bandwidth ? "ev4wd-spy bw [TOPIC]: bytes per second and sample sizes per topic (serialized sizes)"
                        : "ev4wd-spy hz [TOPIC]: sample rate, inter-arrival statistics and lost samples per topic"};
  std::string topic;
  double interval_s = 1.0;
  double duration_s = 0.0;
  double lookup_s = 10.0;
  app.add_option("TOPIC", topic, "one topic (exact name); without it every topic matching --topic / --type");
  add_report_timing(app, interval_s, duration_s);
  add_lookup_timeout(app, lookup_s);
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  return in_session(app.common, bandwidth ? "ev4wd-spy-bw" : "ev4wd-spy-hz", [&](Session& session) {
    RateMeter meter(session, topic, lookup_s);
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    const auto end = deadline(duration_s, t0);
    ReportSchedule schedule(t0, interval_s);
    auto last = t0;
    auto emit = [&](clock::time_point now) {
      nlohmann::json r = meter.report(std::chrono::duration<double>(now - last).count());
      r["t_s"] = std::chrono::duration<double>(now - t0).count();
      last = now;
      if (app.common.json) {
        session.json_line(r);
        return;
      }
      session.line(
          fmt::format("== t {:.2f} s, interval {:.2f} s ==", r["t_s"].get<double>(), r["interval_s"].get<double>()));
      for (const auto& [t, c] : r["topics"].items()) {
        if (bandwidth) {
          session.line(fmt::format("{:<32} {:>12.0f} B/s  mean {:>8.1f} B  min {:>6} B  max {:>6} B  samples {:>8}", t,
                                   c["bytes_per_s"].get<double>(), c["size_mean"].get<double>(),
                                   c["size_min"].get<std::uint64_t>(), c["size_max"].get<std::uint64_t>(),
                                   c["samples"].get<std::uint64_t>()));
        } else {
          session.line(fmt::format(
              "{:<32} {:>10.1f} Hz  interval mean {:>9.6f} s  min {:>9.6f}  max {:>9.6f}  std {:>9.6f}"
              "  lost {:>6}",
              t, c["rate_hz"].get<double>(), c.value("interval_mean_s", 0.0), c.value("interval_min_s", 0.0),
              c.value("interval_max_s", 0.0), c.value("interval_std_s", 0.0), c["lost"].get<std::uint32_t>()));
        }
      }
      for (const auto& [t, why] : r["unreadable"].items()) {
        session.line(fmt::format("{:<32} not read: {}", t, why.get<std::string>()));
      }
    };
    while (!dds::ShutdownSignal::requested()) {
      meter.poll();
      const auto now = clock::now();
      if (now >= end) {
        break;
      }
      if (schedule.due(now)) {
        emit(now);
      }
      std::this_thread::sleep_until(std::min({now + std::chrono::milliseconds(5), schedule.next(), end}));
    }
    meter.poll();
    emit(clock::now());
    return 0;
  });
}

}  // namespace ev4wd::spy

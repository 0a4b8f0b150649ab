#include "rt/latency_histogram.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <nlohmann/json.hpp>

namespace ev4wd::rt {

std::size_t LatencyHistogram::bucket_of(std::uint64_t us) noexcept {
  if (us < kLinearUs) {
    return static_cast<std::size_t>(us);
  }
  const unsigned octave = static_cast<unsigned>(std::bit_width(us)) - 1U;  // floor(log2 us) >= kFirstOctave
  if (octave >= kFirstOctave + kOctaves) {
    return kBuckets - 1;
  }
  const std::uint64_t sub = (us >> (octave - kSubBits)) & (kSub - 1);
  return static_cast<std::size_t>(kLinearUs + (octave - kFirstOctave) * kSub + sub);
}

std::uint64_t LatencyHistogram::bucket_low_us(std::size_t b) noexcept {
  if (b < kLinearUs) {
    return b;
  }
  const std::uint64_t i = b - kLinearUs;
  const unsigned octave = kFirstOctave + static_cast<unsigned>(i / kSub);
  return (1ULL << octave) + (i % kSub) * (1ULL << (octave - kSubBits));
}

void LatencyHistogram::add_ns(std::int64_t ns) noexcept {
  if (ns < 0) {
    ++negative_;
    ns = 0;
  }
  const auto v = static_cast<std::uint64_t>(ns);
  ++buckets_[bucket_of(v / 1000U)];
  ++count_;
  max_ns_ = std::max(max_ns_, v);
  min_ns_ = std::min(min_ns_, v);
  sum_ns_ += static_cast<long double>(v);
}

void LatencyHistogram::add_interval_ns(std::int64_t from_ns, std::int64_t to_ns) noexcept {
  std::int64_t d = 0;
  if (__builtin_sub_overflow(to_ns, from_ns, &d)) {
    ++rejected_;
    return;
  }
  add_ns(d);
}

void LatencyHistogram::add_us(double us) noexcept {
  if (!std::isfinite(us)) {
    ++rejected_;
    return;
  }
  const double ns = std::clamp(us * 1e3, -9.0e18, 9.0e18);
  add_ns(static_cast<std::int64_t>(std::llround(ns)));
}

void LatencyHistogram::merge(const LatencyHistogram& other) noexcept {
  for (std::size_t b = 0; b < kBuckets; ++b) {
    buckets_[b] += other.buckets_[b];
  }
  count_ += other.count_;
  negative_ += other.negative_;
  rejected_ += other.rejected_;
  max_ns_ = std::max(max_ns_, other.max_ns_);
  min_ns_ = std::min(min_ns_, other.min_ns_);
  sum_ns_ += other.sum_ns_;
}

double LatencyHistogram::mean_us() const noexcept {
  return count_ == 0 ? 0.0 : static_cast<double>(sum_ns_ / static_cast<long double>(count_)) * 1e-3;
}

double LatencyHistogram::quantile_us(double q) const noexcept {
  if (count_ == 0) {
    return 0.0;
  }
  q = std::clamp(std::isfinite(q) ? q : 1.0, 0.0, 1.0);
  const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBuckets; ++b) {
    seen += buckets_[b];
    if (seen >= rank) {
      return std::min(static_cast<double>(bucket_low_us(b)), max_us());
    }
  }
  return max_us();
}

LatencyHistogram::Summary LatencyHistogram::summary() const noexcept {
  Summary s;
  s.n = count_;
  s.p50 = quantile_us(0.5);
  s.p99 = quantile_us(0.99);
  s.p999 = quantile_us(0.999);
  s.max = max_us();
  s.mean = mean_us();
  return s;
}

nlohmann::json to_json(const LatencyHistogram& h, bool buckets) {
  const LatencyHistogram::Summary s = h.summary();
  nlohmann::json j = {{"n", s.n}, {"p50", s.p50}, {"p99", s.p99}, {"p999", s.p999}, {"max", s.max}, {"mean", s.mean}};
  if (buckets) {
    nlohmann::json b = nlohmann::json::array();
    for (std::size_t i = 0; i < LatencyHistogram::kBuckets; ++i) {
      if (h.bucket_count(i) != 0) {
        b.push_back({LatencyHistogram::bucket_low_us(i), h.bucket_count(i)});
      }
    }
    j["buckets"] = b;
    j["min_ns"] = h.count() == 0 ? 0.0 : h.min_us() * 1e3;
    j["max_ns"] = h.max_us() * 1e3;
    j["sum_ns"] = h.sum_ns();
    j["negative"] = h.negative();
  }
  return j;
}

LatencyHistogram histogram_from_json(const nlohmann::json& j) {
  LatencyHistogram h;
  for (const auto& b : j.at("buckets")) {
    const auto n = b.at(1).get<std::uint64_t>();
    h.buckets_[LatencyHistogram::bucket_of(b.at(0).get<std::uint64_t>())] += n;
    h.count_ += n;
  }
  h.negative_ = j.at("negative").get<std::uint64_t>();
  h.max_ns_ = static_cast<std::uint64_t>(std::llround(j.at("max_ns").get<double>()));
  h.min_ns_ = h.count_ == 0 ? ~0ULL : static_cast<std::uint64_t>(std::llround(j.at("min_ns").get<double>()));
  h.sum_ns_ = static_cast<long double>(j.at("sum_ns").get<double>());
  return h;
}

}  // namespace ev4wd::rt

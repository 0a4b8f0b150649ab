// A fixed-size log-linear histogram of durations: exact to 1 us below kLinearUs (1024 us), then 64 buckets per
// octave (each within 1/64 of its value) up to 2^32 us (about 71 min); beyond that, the last bucket. Memory is the
// same for a second as for an hour (no sample buffer); add() never allocates, never throws, and is O(1), so it is
// safe in a control loop. Not thread-safe: one writer (or the caller's lock).
//
// The quantiles are those of the bucket counts: the lower bound of the bucket that holds the rank ceil(q n) value
// (below 1024 us: the value rounded down to the microsecond), never above the exact maximum. The maximum, the
// minimum and the mean are exact.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>

namespace ev4wd::rt {

class LatencyHistogram;
LatencyHistogram histogram_from_json(const nlohmann::json& j);

class LatencyHistogram {
 public:
  static constexpr std::uint64_t kLinearUs = 1024;  ///< 1 us buckets below this
  static constexpr unsigned kSubBits = 6;           ///< 2^kSubBits buckets per octave above it
  static constexpr std::uint64_t kSub = 1ULL << kSubBits;
  static constexpr unsigned kFirstOctave = 10;  ///< log2(kLinearUs)
  static constexpr unsigned kOctaves = 22;      ///< 2^10 .. 2^32 us
  static constexpr std::size_t kBuckets = kLinearUs + kOctaves * kSub;

  /// One duration in nanoseconds (a negative one counts as 0 and is counted in negative()).
  void add_ns(std::int64_t ns) noexcept;
  /// The time from `from_ns` to `to_ns` (stamps on one clock, e.g. one read off the wire): a difference that does
  /// not fit an int64 (a forged or corrupt stamp) is counted in rejected() only, never computed with overflow.
  void add_interval_ns(std::int64_t from_ns, std::int64_t to_ns) noexcept;
  /// One duration in microseconds (non-finite values are counted in rejected() only).
  void add_us(double us) noexcept;
  /// Adds another histogram's counts (e.g. the four wheels' into one).
  void merge(const LatencyHistogram& other) noexcept;
  void clear() noexcept { *this = LatencyHistogram{}; }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t negative() const noexcept { return negative_; }
  [[nodiscard]] std::uint64_t rejected() const noexcept { return rejected_; }
  [[nodiscard]] double max_us() const noexcept { return static_cast<double>(max_ns_) * 1e-3; }
  [[nodiscard]] double min_us() const noexcept { return count_ == 0 ? 0.0 : static_cast<double>(min_ns_) * 1e-3; }
  [[nodiscard]] double mean_us() const noexcept;
  [[nodiscard]] double sum_ns() const noexcept { return static_cast<double>(sum_ns_); }
  /// q in [0, 1]; 0 for an empty histogram.
  [[nodiscard]] double quantile_us(double q) const noexcept;

  /// The bucket that holds `us` whole microseconds, and that bucket's lower bound (us).
  [[nodiscard]] static std::size_t bucket_of(std::uint64_t us) noexcept;
  [[nodiscard]] static std::uint64_t bucket_low_us(std::size_t b) noexcept;
  [[nodiscard]] std::uint64_t bucket_count(std::size_t b) const noexcept { return buckets_[b]; }

  struct Summary {
    std::uint64_t n = 0;
    double p50 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0, mean = 0.0;
  };
  [[nodiscard]] Summary summary() const noexcept;

 private:
  friend LatencyHistogram histogram_from_json(const nlohmann::json& j);
  std::array<std::uint64_t, kBuckets> buckets_{};
  std::uint64_t count_ = 0;
  std::uint64_t negative_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t max_ns_ = 0;
  std::uint64_t min_ns_ = ~0ULL;
  long double sum_ns_ = 0.0L;
};

/// {"n", "p50", "p99", "p999", "max", "mean"} (us), and with `buckets` also "buckets": [[lower bound us, count],
/// ...] for the non-empty buckets and "min_ns", "max_ns", "sum_ns", "negative": what from_json needs to rebuild it
/// (a launcher merges the histograms of several processes). Allocates: not for the loop.
nlohmann::json to_json(const LatencyHistogram& h, bool buckets);
/// The histogram to_json(h, true) wrote; throws nlohmann::json::exception on a malformed one.
LatencyHistogram histogram_from_json(const nlohmann::json& j);

}  // namespace ev4wd::rt

// LatencyHistogram: exact to the microsecond below 1 ms, within 1/64 above, the same memory for any run length;
// quantiles agree with those of the sorted samples (the rule LatencyStats used), merging equals adding.
#include "rt/latency_histogram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

namespace {

using ev4wd::rt::LatencyHistogram;

/// The sorted-sample quantile: the value of rank ceil(q n).
double reference_quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto i = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())))) - 1;
  return v[std::min(i, v.size() - 1)];
}

TEST(LatencyHistogram, BucketsAreOneMicrosecondBelowTheLinearLimit) {
  for (std::uint64_t us = 0; us < LatencyHistogram::kLinearUs; ++us) {
    ASSERT_EQ(LatencyHistogram::bucket_of(us), us);
    ASSERT_EQ(LatencyHistogram::bucket_low_us(us), us);
  }
}

TEST(LatencyHistogram, BucketsAboveAreContiguousAndWithinOneSixtyFourth) {
  // Every bucket's lower bound maps to that bucket, the next bucket starts where it ends, and a bucket is no wider
  // than 1/64 of its lower bound.
  for (std::size_t b = LatencyHistogram::kLinearUs; b + 1 < LatencyHistogram::kBuckets; ++b) {
    const std::uint64_t lo = LatencyHistogram::bucket_low_us(b);
    const std::uint64_t next = LatencyHistogram::bucket_low_us(b + 1);
    ASSERT_EQ(LatencyHistogram::bucket_of(lo), b);
    ASSERT_EQ(LatencyHistogram::bucket_of(next - 1), b);
    ASSERT_LE(static_cast<double>(next - lo), static_cast<double>(lo) / 64.0) << b;
  }
  EXPECT_EQ(LatencyHistogram::bucket_low_us(LatencyHistogram::kLinearUs), LatencyHistogram::kLinearUs);
}

TEST(LatencyHistogram, ValuesBeyondTheLastOctaveGoToTheLastBucket) {
  LatencyHistogram h;
  h.add_ns(std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(h.bucket_count(LatencyHistogram::kBuckets - 1), 1U);
  EXPECT_EQ(h.count(), 1U);
}

TEST(LatencyHistogram, QuantilesBelowOneMillisecondAreTheSortedSamplesToTheMicrosecond) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> d(std::log(300.0), 0.4);
  std::vector<double> us;
  LatencyHistogram h;
  for (int i = 0; i < 50'000; ++i) {
    const double v = std::floor(std::min(d(rng), 1023.0));  // whole microseconds: exact buckets
    us.push_back(v);
    h.add_us(v);
  }
  for (const double q : {0.0, 0.01, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    EXPECT_DOUBLE_EQ(h.quantile_us(q), reference_quantile(us, q)) << q;
  }
  EXPECT_DOUBLE_EQ(h.max_us(), *std::max_element(us.begin(), us.end()));
}

TEST(LatencyHistogram, QuantilesAboveAreWithinTheBucketWidth) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> d(900.0, 40'000.0);
  std::vector<double> us;
  LatencyHistogram h;
  for (int i = 0; i < 20'000; ++i) {
    us.push_back(d(rng));
    h.add_us(us.back());
  }
  for (const double q : {0.5, 0.9, 0.99}) {
    const double ref = reference_quantile(us, q);
    EXPECT_LE(h.quantile_us(q), ref) << q;
    EXPECT_GE(h.quantile_us(q), ref * (1.0 - 1.0 / 64.0) - 1.0) << q;
  }
  EXPECT_NEAR(h.max_us(), *std::max_element(us.begin(), us.end()), 1e-3);  // exact (to the nanosecond)
}

TEST(LatencyHistogram, MeanIsExactAndNegativeAndNonFiniteAreCountedApart) {
  LatencyHistogram h;
  h.add_us(10.0);
  h.add_us(30.0);
  h.add_ns(-5);
  h.add_us(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(h.count(), 3U);
  EXPECT_EQ(h.negative(), 1U);
  EXPECT_EQ(h.rejected(), 1U);
  EXPECT_DOUBLE_EQ(h.mean_us(), 40.0 / 3.0);
  EXPECT_DOUBLE_EQ(h.min_us(), 0.0);
}

TEST(LatencyHistogram, AnIntervalFromAForgedStampIsRejectedNotOverflowed) {
  // Stamps read off the wire: a writer may send any int64. The interval is taken without overflow.
  LatencyHistogram h;
  const std::int64_t now = 5'000'000'000;
  h.add_interval_ns(now - 250'000, now);  // 250 us
  h.add_interval_ns(std::numeric_limits<std::int64_t>::min(), now);
  h.add_interval_ns(std::numeric_limits<std::int64_t>::max(), -now);
  h.add_interval_ns(now + 1000, now);  // a stamp from the future: negative, counted as such
  EXPECT_EQ(h.count(), 2U);
  EXPECT_EQ(h.rejected(), 2U);
  EXPECT_EQ(h.negative(), 1U);
  EXPECT_DOUBLE_EQ(h.max_us(), 250.0);
}

TEST(LatencyHistogram, AnEmptyHistogramReportsZeros) {
  const LatencyHistogram h;
  const LatencyHistogram::Summary s = h.summary();
  EXPECT_EQ(s.n, 0U);
  EXPECT_EQ(s.p50, 0.0);
  EXPECT_EQ(s.p99, 0.0);
  EXPECT_EQ(s.max, 0.0);
  EXPECT_EQ(s.mean, 0.0);
}

TEST(LatencyHistogram, MergingEqualsAddingEverySample) {
  LatencyHistogram a;
  LatencyHistogram b;
  LatencyHistogram all;
  for (int i = 0; i < 3000; ++i) {
    const std::int64_t ns = 1000LL * ((i * 37) % 5000) + i;
    (i % 3 == 0 ? a : b).add_ns(ns);
    all.add_ns(ns);
  }
  a.merge(b);
  for (std::size_t k = 0; k < LatencyHistogram::kBuckets; ++k) {
    ASSERT_EQ(a.bucket_count(k), all.bucket_count(k));
  }
  EXPECT_EQ(a.count(), all.count());
  EXPECT_EQ(a.max_us(), all.max_us());
  EXPECT_DOUBLE_EQ(a.mean_us(), all.mean_us());
}

TEST(LatencyHistogram, JsonRoundTripKeepsEveryBucketAndTheExactExtremes) {
  LatencyHistogram h;
  for (int i = 0; i < 1000; ++i) {
    h.add_ns(1234LL * i + 17);
  }
  h.add_ns(-1);
  const nlohmann::json j = to_json(h, /*buckets=*/true);
  const LatencyHistogram back = ev4wd::rt::histogram_from_json(j);
  for (std::size_t k = 0; k < LatencyHistogram::kBuckets; ++k) {
    ASSERT_EQ(back.bucket_count(k), h.bucket_count(k));
  }
  EXPECT_EQ(back.count(), h.count());
  EXPECT_EQ(back.negative(), 1U);
  EXPECT_DOUBLE_EQ(back.max_us(), h.max_us());
  EXPECT_DOUBLE_EQ(back.min_us(), h.min_us());
  EXPECT_DOUBLE_EQ(back.mean_us(), h.mean_us());
  EXPECT_EQ(to_json(back, false), to_json(h, false));
}

TEST(LatencyHistogram, MemoryDoesNotGrowWithTheSamples) {
  // The histogram is a fixed array: an hour of 1 kHz samples costs what a second does.
  static_assert(sizeof(LatencyHistogram) < 32 * 1024);
  LatencyHistogram h;
  for (int i = 0; i < 3'600'000; ++i) {
    h.add_ns(250'000 + (i % 1000) * 1000);
  }
  EXPECT_EQ(h.count(), 3'600'000U);
  EXPECT_DOUBLE_EQ(h.quantile_us(0.5), 749.0);
}

}  // namespace

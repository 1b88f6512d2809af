// LatencyHistogram: bucketing error bound, quantiles of known data, and exact
// counts when one thread records while another reads.
#include "lsre/rt/latency_histogram.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <random>
#include <thread>

namespace lsre::rt {
namespace {

TEST(LatencyHistogram, BucketsBoundTheRelativeError) {
  std::mt19937_64 random(3);
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t value = random() >> std::uniform_int_distribution<int>(1, 63)(random);
    const std::size_t bucket = LatencyHistogram::bucket_of(value);
    ASSERT_LT(bucket, LatencyHistogram::kBucketCount);
    const std::uint64_t upper = LatencyHistogram::bucket_upper_bound(bucket);
    ASSERT_GE(upper, value);
    ASSERT_LE(static_cast<double>(upper - value), static_cast<double>(value) / 16.0 + 1.0) << value;
    if (bucket > 0) {
      ASSERT_LT(LatencyHistogram::bucket_upper_bound(bucket - 1), value) << value;
    }
  }
  EXPECT_EQ(LatencyHistogram::bucket_of(0), 0U);
  EXPECT_EQ(LatencyHistogram::bucket_of(15), 15U);
  EXPECT_LT(LatencyHistogram::bucket_of(UINT64_MAX), LatencyHistogram::kBucketCount);
}

TEST(LatencyHistogram, QuantilesOfAKnownDistribution) {
  LatencyHistogram histogram;
  EXPECT_EQ(histogram.quantile_ns(0.5), 0);
  for (std::int64_t value = 1; value <= 10000; ++value) histogram.record(value * 1000);  // 1 us .. 10 ms
  const LatencySummary summary = histogram.summary();
  EXPECT_EQ(summary.count, 10000U);
  EXPECT_EQ(summary.max_ns, 10'000'000);
  EXPECT_NEAR(static_cast<double>(summary.mean_ns), 5'000'500.0, 1.0);
  auto within_bucket = [](std::int64_t reported, double truth) {
    return reported >= truth && reported <= truth * (1.0 + 1.0 / 16.0);
  };
  EXPECT_TRUE(within_bucket(summary.median_ns, 5'000'000)) << summary.median_ns;
  EXPECT_TRUE(within_bucket(summary.p99_ns, 9'900'000)) << summary.p99_ns;
  EXPECT_TRUE(within_bucket(summary.p999_ns, 9'990'000)) << summary.p999_ns;
  EXPECT_EQ(histogram.quantile_ns(1.0), 10'000'000) << "capped at the largest sample";
  EXPECT_EQ(histogram.quantile_ns(std::nan("")), histogram.quantile_ns(0.0));
}

TEST(LatencyHistogram, NegativeDurationsCountAsZero) {
  LatencyHistogram histogram;
  histogram.record(-5);
  EXPECT_EQ(histogram.count(), 1U);
  EXPECT_EQ(histogram.quantile_ns(1.0), 0);
}

TEST(LatencyHistogram, ReaderDuringRecordingSeesMonotonicCountsAndFinalTotal) {
  auto histogram = std::make_unique<LatencyHistogram>();
  constexpr int kSamples = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (int i = 0; i < kSamples; ++i) histogram->record(i % 5000);
    done.store(true, std::memory_order_release);
  });
  std::uint64_t previous = 0;
  std::uint64_t went_back = 0;
  while (!done.load(std::memory_order_acquire)) {
    const LatencySummary summary = histogram->summary();
    if (summary.count < previous) ++went_back;
    previous = summary.count;
    if (summary.count > 0 && (summary.median_ns < 0 || summary.max_ns > 4999)) ++went_back;
    if (summary.median_ns > summary.p99_ns || summary.p99_ns > summary.p999_ns) ++went_back;
  }
  writer.join();
  EXPECT_EQ(went_back, 0U);
  EXPECT_EQ(histogram->count(), static_cast<std::uint64_t>(kSamples));
  EXPECT_EQ(histogram->max_ns(), 4999);
}

}  // namespace
}  // namespace lsre::rt

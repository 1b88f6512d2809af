// LatencyHistogram's read side (see latency_histogram.hpp).
#include "lsre/rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace lsre::rt {

std::uint64_t LatencyHistogram::count() const noexcept {
  std::uint64_t total = 0;
  for (const auto& bucket : counts_) total += bucket.load(std::memory_order_relaxed);
  return total;
}

std::int64_t LatencyHistogram::quantile_ns(double quantile) const noexcept {
  std::array<std::uint64_t, kBucketCount> snapshot;
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < kBucketCount; ++i) {
    snapshot[i] = counts_[i].load(std::memory_order_relaxed);
    total += snapshot[i];
  }
  if (total == 0) return 0;
  const double clamped = std::clamp(quantile, 0.0, 1.0);
  const auto rank =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(total))));
  std::uint64_t cumulative = 0;
  std::size_t bucket = 0;
  for (; bucket < kBucketCount; ++bucket) {
    cumulative += snapshot[bucket];
    if (cumulative >= rank) break;
  }
  const std::uint64_t upper = bucket_upper_bound(std::min(bucket, kBucketCount - 1));
  return static_cast<std::int64_t>(std::min(upper, max_ns_.load(std::memory_order_relaxed)));
}

LatencySummary LatencyHistogram::summary() const noexcept {
  LatencySummary summary;
  summary.count = count();
  if (summary.count == 0) return summary;
  summary.mean_ns = static_cast<std::int64_t>(sum_ns_.load(std::memory_order_relaxed) / summary.count);
  summary.median_ns = quantile_ns(0.5);
  summary.p99_ns = quantile_ns(0.99);
  summary.p999_ns = quantile_ns(0.999);
  summary.max_ns = max_ns();
  return summary;
}

}  // namespace lsre::rt

// LatencyHistogram's read side (see latency_histogram.hpp).
#include "lsre/rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace lsre::rt {

std::uint64_t LatencyHistogram::take_snapshot(Snapshot& counts) const noexcept {
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < kBucketCount; ++i) {
    counts[i] = counts_[i].load(std::memory_order_acquire);
    total += counts[i];
  }
  return total;
}

std::int64_t LatencyHistogram::quantile_of(const Snapshot& counts, std::uint64_t total,
                                           double quantile) const noexcept {
  if (total == 0) return 0;
  const double clamped = std::isnan(quantile) ? 0.0 : std::clamp(quantile, 0.0, 1.0);
  const auto rank =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(total))));
  std::uint64_t cumulative = 0;
  std::size_t bucket = 0;
  for (; bucket + 1 < kBucketCount; ++bucket) {
    cumulative += counts[bucket];
    if (cumulative >= rank) break;
  }
  const std::uint64_t upper = bucket_upper_bound(bucket);
  return static_cast<std::int64_t>(std::min(upper, max_ns_.load(std::memory_order_relaxed)));
}

std::uint64_t LatencyHistogram::count() const noexcept {
  std::uint64_t total = 0;
  for (const auto& bucket : counts_) total += bucket.load(std::memory_order_relaxed);
  return total;
}

std::int64_t LatencyHistogram::quantile_ns(double quantile) const noexcept {
  Snapshot counts;
  const std::uint64_t total = take_snapshot(counts);
  return quantile_of(counts, total, quantile);
}

LatencySummary LatencyHistogram::summary() const noexcept {
  Snapshot counts;
  LatencySummary summary;
  summary.count = take_snapshot(counts);
  if (summary.count == 0) return summary;
  summary.median_ns = quantile_of(counts, summary.count, 0.5);
  summary.p99_ns = quantile_of(counts, summary.count, 0.99);
  summary.p999_ns = quantile_of(counts, summary.count, 0.999);
  summary.max_ns = max_ns();
  // The sum may include samples recorded after the snapshot; the mean is of
  // the same order either way, and never divides by zero.
  summary.mean_ns = static_cast<std::int64_t>(sum_ns_.load(std::memory_order_relaxed) / summary.count);
  return summary;
}

}  // namespace lsre::rt

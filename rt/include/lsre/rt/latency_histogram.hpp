// LatencyHistogram: fixed buckets for durations in nanoseconds, recorded on a
// real-time thread and read (median, p99, p99.9, max) from any other thread
// without locks.
//
// Buckets are log-linear: exact below 16 ns, then 16 linear sub-buckets per
// power of two, so a reported quantile is at most 1/16 (6.25 %) above the true
// value, over the whole int64 range, in 976 counters (7.6 KiB, no heap).
//
// Memory ordering: a sample updates max and sum (relaxed), then its bucket
// count (release); a reader acquires the counts, then reads max and sum, so
// every sample it counts is covered by the max it reports. A summary is
// computed from one pass over the counts: its quantiles and count agree with
// each other, give or take samples recorded during that pass. No reader can
// stall a writer.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace lsre::rt {

/// A consistent-enough view of a LatencyHistogram, in nanoseconds.
struct LatencySummary {
  std::uint64_t count = 0;
  std::int64_t mean_ns = 0;
  std::int64_t median_ns = 0;
  std::int64_t p99_ns = 0;
  std::int64_t p999_ns = 0;
  std::int64_t max_ns = 0;
};

class LatencyHistogram {
 public:
  static constexpr int kSubBucketBits = 4;
  static constexpr std::size_t kSubBuckets = std::size_t{1} << kSubBucketBits;
  static constexpr std::size_t kBucketCount = kSubBuckets + (64 - kSubBucketBits) * kSubBuckets;

  LatencyHistogram() noexcept = default;
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  /// Records one duration; a negative one counts as 0. Lock-free, any thread.
  void record(std::int64_t duration_ns) noexcept {
    const std::uint64_t value = duration_ns < 0 ? 0 : static_cast<std::uint64_t>(duration_ns);
    std::uint64_t seen_max = max_ns_.load(std::memory_order_relaxed);
    while (value > seen_max && !max_ns_.compare_exchange_weak(seen_max, value, std::memory_order_relaxed)) {
    }
    sum_ns_.fetch_add(value, std::memory_order_relaxed);
    // Release: a reader that acquires this count also sees the max and sum
    // that include the sample, so a quantile is never capped below it.
    counts_[bucket_of(value)].fetch_add(1, std::memory_order_release);
  }

  /// Samples recorded so far.
  [[nodiscard]] std::uint64_t count() const noexcept;

  /// The smallest bucket upper bound at or below which at least a fraction
  /// `quantile` (0..1; NaN counts as 0) of samples lie, capped at the largest
  /// sample; 0 when empty.
  [[nodiscard]] std::int64_t quantile_ns(double quantile) const noexcept;

  [[nodiscard]] std::int64_t max_ns() const noexcept {
    return static_cast<std::int64_t>(max_ns_.load(std::memory_order_relaxed));
  }

  /// Count, mean, median, p99, p99.9 and max from one pass over the counts.
  [[nodiscard]] LatencySummary summary() const noexcept;

  /// Bucket index of a value, and the largest value of a bucket: public so
  /// that tests can check the bucketing's error bound directly.
  [[nodiscard]] static constexpr std::size_t bucket_of(std::uint64_t value) noexcept {
    if (value < kSubBuckets) return static_cast<std::size_t>(value);
    const int exponent = std::bit_width(value) - 1;  // >= kSubBucketBits
    const int shift = exponent - kSubBucketBits;
    return kSubBuckets + static_cast<std::size_t>(shift) * kSubBuckets +
           static_cast<std::size_t>((value >> shift) - kSubBuckets);
  }
  [[nodiscard]] static constexpr std::uint64_t bucket_upper_bound(std::size_t bucket) noexcept {
    if (bucket < kSubBuckets) return bucket;
    const std::size_t shift = (bucket - kSubBuckets) / kSubBuckets;
    const std::uint64_t sub_bucket = (bucket - kSubBuckets) % kSubBuckets + kSubBuckets;
    return ((sub_bucket + 1) << shift) - 1;
  }

 private:
  using Snapshot = std::array<std::uint64_t, kBucketCount>;

  /// Copies every count (acquire) into `counts` and returns their total.
  std::uint64_t take_snapshot(Snapshot& counts) const noexcept;
  /// The quantile of a snapshot; the max is read after the snapshot was taken.
  std::int64_t quantile_of(const Snapshot& counts, std::uint64_t total, double quantile) const noexcept;

  std::array<std::atomic<std::uint64_t>, kBucketCount> counts_{};
  std::atomic<std::uint64_t> sum_ns_{0};
  std::atomic<std::uint64_t> max_ns_{0};
};

}  // namespace lsre::rt

// Helpers for comparing engine outputs with the libtorch reference.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

namespace lsre::test {

/// The worst element-wise difference relative to the reference's largest
/// magnitude: "within 1e-4 relative" means this is at most 1e-4.
inline double relative_difference(std::span<const float> actual, std::span<const float> reference) {
  double largest = 1e-6;
  for (float value : reference) largest = std::max(largest, static_cast<double>(std::fabs(value)));
  double worst = 0.0;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    worst = std::max(worst, std::fabs(static_cast<double>(actual[i]) - reference[i]));
  }
  return worst / largest;
}

inline ::testing::AssertionResult within_relative(std::span<const float> actual, std::span<const float> reference,
                                                  double tolerance = 1e-4) {
  if (actual.size() != reference.size()) {
    return ::testing::AssertionFailure() << "sizes differ: " << actual.size() << " vs " << reference.size();
  }
  for (std::size_t i = 0; i < actual.size(); ++i) {
    if (!std::isfinite(actual[i])) return ::testing::AssertionFailure() << "element " << i << " is not finite";
  }
  const double difference = relative_difference(actual, reference);
  if (difference <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "relative difference " << difference << " > " << tolerance;
}

}  // namespace lsre::test

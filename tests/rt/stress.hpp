// Helpers shared by the two-thread stress tests of rt/: a time limit that
// scales with the build (sanitizers run many times slower) and a payload whose
// fields check each other, so a torn or mixed-up value is detectable.
#pragma once

#include <chrono>
#include <cstdint>

namespace lsre::test {

/// How long a stress test may hammer a structure.
inline std::chrono::milliseconds stress_duration() {
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
  return std::chrono::milliseconds(1500);
#else
  return std::chrono::milliseconds(500);
#endif
}

/// A value derived from a sequence number in several independent ways.
struct CheckedValue {
  std::uint64_t sequence = 0;
  std::uint64_t square = 0;
  std::uint64_t mixed = 0;
  std::uint64_t inverted = ~std::uint64_t{0};
};

inline std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  return x;
}

inline CheckedValue make_checked(std::uint64_t sequence) {
  return {sequence, sequence * sequence, mix(sequence), ~sequence};
}

inline bool is_consistent(const CheckedValue& value) {
  return value.square == value.sequence * value.sequence && value.mixed == mix(value.sequence) &&
         value.inverted == ~value.sequence;
}

}  // namespace lsre::test

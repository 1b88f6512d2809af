// The cache-line size that rt/ pads shared indices to, so that a producer's and
// a consumer's hot atomics never share a line (false sharing).
#pragma once

#include <cstddef>

namespace lsre::rt {

/// Destructive-interference distance used for padding. 64 bytes holds for the
/// x86-64 and ARMv8 cores lsre targets; std::hardware_destructive_interference_size
/// is avoided because GCC warns that its value may change between compilers.
inline constexpr std::size_t kCacheLineSize = 64;

}  // namespace lsre::rt

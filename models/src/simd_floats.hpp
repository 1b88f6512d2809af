// SimdFloats: the widest float vector the target's registers hold, as a GCC
// vector type, and how many such registers the target has. The CPU kernels
// size their register tiles from these two numbers: a tile planned for
// AVX-512's 32 registers of 16 floats spills on AVX2's 16 registers of 8 and
// ran 25x slower there. Internal to the CPU engine.
#pragma once

namespace lsre::models {

#if defined(__AVX512F__)
inline constexpr int kSimdLanes = 16;
inline constexpr int kSimdRegisters = 32;
#elif defined(__AVX__)
inline constexpr int kSimdLanes = 8;
inline constexpr int kSimdRegisters = 16;
#elif defined(__aarch64__)
inline constexpr int kSimdLanes = 4;  // NEON
inline constexpr int kSimdRegisters = 32;
#else  // SSE2 and other 128-bit SIMD
inline constexpr int kSimdLanes = 4;
inline constexpr int kSimdRegisters = 16;
#endif

/// Accumulators a kernel may keep in registers: the rest hold the operands.
inline constexpr int kMaxAccumulators = kSimdRegisters * 3 / 4;

using SimdFloats = float __attribute__((vector_size(kSimdLanes * sizeof(float))));

}  // namespace lsre::models

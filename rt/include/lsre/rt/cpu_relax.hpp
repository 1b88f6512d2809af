// cpu_relax(): the processor's spin-wait hint, for loops that re-read a value
// another core is about to change. It saves power and, on x86, avoids the
// pipeline flush that a tight load loop suffers when the line is written.
#pragma once

namespace lsre::rt {

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__) || defined(__arm__)
  asm volatile("yield" ::: "memory");
#endif
}

}  // namespace lsre::rt

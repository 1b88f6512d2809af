// AllocationCounter (see allocation_counter.hpp): the counters and the
// interposed allocation functions.
#include "allocation_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define LSRE_SANITIZER_OWNS_MALLOC 1
// Exported by GCC's libasan and libtsan (GCC ships no header declaring it).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
#endif

namespace {

// Zero-initialised and trivially constructible: usable from the first malloc
// of the process, before any constructor has run, without allocating.
std::atomic<std::uint64_t> process_allocations{0};
thread_local std::uint64_t thread_allocations = 0;

inline void count_allocation() noexcept {
  process_allocations.fetch_add(1, std::memory_order_relaxed);
  ++thread_allocations;
}

}  // namespace

namespace lsre::test {

AllocationCounter::AllocationCounter() noexcept
    : process_start_(process_allocations.load(std::memory_order_relaxed)), thread_start_(thread_allocations) {}

std::uint64_t AllocationCounter::allocations() const noexcept {
  return process_allocations.load(std::memory_order_relaxed) - process_start_;
}

std::uint64_t AllocationCounter::allocations_on_this_thread() const noexcept {
  return thread_allocations - thread_start_;
}

}  // namespace lsre::test

#ifdef LSRE_SANITIZER_OWNS_MALLOC

namespace {
void on_sanitizer_malloc(const volatile void*, std::size_t) { count_allocation(); }
void on_sanitizer_free(const volatile void*) {}
[[maybe_unused]] const int sanitizer_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(on_sanitizer_malloc, on_sanitizer_free);
}  // namespace

#else

// glibc's own implementations, which an executable's malloc may call.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);

void* malloc(std::size_t size) {
  count_allocation();
  return __libc_malloc(size);
}

void* calloc(std::size_t count, std::size_t size) {
  count_allocation();
  return __libc_calloc(count, size);
}

void* realloc(void* pointer, std::size_t size) {
  count_allocation();
  return __libc_realloc(pointer, size);
}

void* memalign(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) {
  if (alignment == 0 || (alignment & (alignment - 1)) != 0) {
    errno = EINVAL;
    return nullptr;
  }
  count_allocation();
  return __libc_memalign(alignment, size);
}

void* valloc(std::size_t size) {
  count_allocation();
  return __libc_valloc(size);
}

void* pvalloc(std::size_t size) {
  count_allocation();
  return __libc_pvalloc(size);
}

int posix_memalign(void** result, std::size_t alignment, std::size_t size) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  count_allocation();
  void* memory = __libc_memalign(alignment, size);
  if (memory == nullptr) return ENOMEM;
  *result = memory;
  return 0;
}
}

#endif

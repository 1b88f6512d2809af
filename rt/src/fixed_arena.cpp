// FixedArena (see fixed_arena.hpp): one anonymous mapping, huge-page aligned
// when it is large enough to hold a huge page.
#include "lsre/rt/fixed_arena.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

namespace lsre::rt {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;

std::size_t round_up(std::size_t bytes, std::size_t multiple) { return (bytes + multiple - 1) / multiple * multiple; }

}  // namespace

FixedArena::FixedArena(std::size_t capacity_bytes) : capacity_(capacity_bytes) {
  if (capacity_bytes > std::numeric_limits<std::size_t>::max() / 2) throw std::bad_alloc();  // rounding would wrap
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const bool huge = capacity_bytes >= kHugePage;
  const std::size_t block_bytes = round_up(std::max<std::size_t>(capacity_bytes, 1), huge ? kHugePage : page);
  // A huge-page block needs a 2 MiB boundary, which mmap does not promise:
  // map 2 MiB more and give back the unaligned head and the tail. The mapping
  // starts inaccessible and becomes writable after the advice: under
  // mlockall(MCL_FUTURE) the kernel may fill a writable mapping inside mmap,
  // before the advice exists; it fills a locked one in mprotect instead.
  const std::size_t request = huge ? block_bytes + kHugePage : block_bytes;
  void* mapped = mmap(nullptr, request, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (mapped == MAP_FAILED) throw std::bad_alloc();
  auto* start = static_cast<std::byte*>(mapped);
  if (huge) {
    const auto address = reinterpret_cast<std::uintptr_t>(start);
    auto* aligned = reinterpret_cast<std::byte*>(round_up(address, kHugePage));
    const auto head = static_cast<std::size_t>(aligned - start);
    // A failed trim (at vm.max_map_count) only leaves unused address space mapped.
    if (head > 0) munmap(start, head);
    const std::size_t tail = request - head - block_bytes;
    if (tail > 0) munmap(aligned + block_bytes, tail);
    start = aligned;
    // Advice only: without transparent huge pages the arena works on 4 KiB pages.
    madvise(start, block_bytes, MADV_HUGEPAGE);
  }
  if (mprotect(start, block_bytes, PROT_READ | PROT_WRITE) != 0) {
    munmap(start, block_bytes);
    throw std::bad_alloc();
  }
  block_ = start;
  mapping_bytes_ = block_bytes;
}

FixedArena::~FixedArena() { munmap(block_, mapping_bytes_); }

void* FixedArena::allocate(std::size_t bytes, std::size_t alignment) noexcept {
  if (alignment == 0 || (alignment & (alignment - 1)) != 0) return nullptr;
  const auto base = reinterpret_cast<std::uintptr_t>(block_);
  const std::uintptr_t aligned = (base + used_ + alignment - 1) & ~(static_cast<std::uintptr_t>(alignment) - 1);
  const std::size_t offset = aligned - base;
  if (offset > capacity_ || bytes > capacity_ - offset) return nullptr;
  used_ = offset + bytes;
  high_water_mark_ = std::max(high_water_mark_, used_);
  return block_ + offset;
}

std::size_t FixedArena::huge_page_bytes() const {
  // smaps lists each mapping as "start-end perms ..." followed by its
  // counters; the arena's own mapping is the one whose range holds block_.
  std::ifstream smaps("/proc/self/smaps");
  const auto address = reinterpret_cast<std::uintptr_t>(block_);
  bool inside = false;
  std::string line;
  while (std::getline(smaps, line)) {
    unsigned long first = 0;
    unsigned long last = 0;
    if (std::sscanf(line.c_str(), "%lx-%lx ", &first, &last) == 2) {
      inside = first <= address && address < last;
      continue;
    }
    unsigned long kilobytes = 0;
    if (inside && std::sscanf(line.c_str(), "AnonHugePages: %lu kB", &kilobytes) == 1) {
      return std::min<std::size_t>(kilobytes * 1024, capacity_);
    }
  }
  return 0;
}

}  // namespace lsre::rt

// FixedArena (see fixed_arena.hpp).
#include "lsre/rt/fixed_arena.hpp"

#include <algorithm>

namespace lsre::rt {

FixedArena::FixedArena(std::size_t capacity_bytes)
    : block_(static_cast<std::byte*>(::operator new(capacity_bytes, kBlockAlignment))), capacity_(capacity_bytes) {}

FixedArena::~FixedArena() { ::operator delete(block_, kBlockAlignment); }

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

}  // namespace lsre::rt

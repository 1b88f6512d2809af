// ReconnectBackoff: the wait before the next attempt to reopen a device that
// went away (a camera unplugged, a CAN interface down): doubling from a first
// delay up to a ceiling, back to the first after a success. It keeps a lost
// device from being hammered while a returning one is picked up soon.
#pragma once

#include <algorithm>
#include <cstdint>

namespace lsre::hal {

class ReconnectBackoff {
 public:
  /// Delays below 1 ns are taken as 1 ns.
  constexpr ReconnectBackoff(std::int64_t first_delay_ns, std::int64_t max_delay_ns) noexcept
      : first_ns_(std::max<std::int64_t>(first_delay_ns, 1)),
        max_ns_(std::max(first_ns_, max_delay_ns)),
        next_ns_(first_ns_) {}

  /// The delay before the next attempt; each call doubles the one after it.
  constexpr std::int64_t next_delay_ns() noexcept {
    const std::int64_t delay = next_ns_;
    next_ns_ = next_ns_ > max_ns_ / 2 ? max_ns_ : std::min(max_ns_, next_ns_ * 2);  // no overflow near the ceiling
    ++failures_;
    return delay;
  }

  /// After a successful reopen: the next failure waits the first delay again.
  constexpr void reset() noexcept {
    next_ns_ = first_ns_;
    failures_ = 0;
  }

  /// Failed attempts since the last reset.
  [[nodiscard]] constexpr std::uint64_t failures() const noexcept { return failures_; }

 private:
  std::int64_t first_ns_;
  std::int64_t max_ns_;
  std::int64_t next_ns_;
  std::uint64_t failures_ = 0;
};

}  // namespace lsre::hal

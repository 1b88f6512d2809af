// The DBC signal codec (see dbc.hpp): bit extraction and insertion in both
// byte orders, scaling, multiplexing.
//
// Little endian (Intel, @1): bit i of the signal is frame bit start + i, where
// frame bit b is bit b % 8 of byte b / 8.
// Big endian (Motorola, @0): the start bit is the signal's most significant
// bit in the same numbering; walking towards less significant bits goes down
// within a byte and, past bit 0, on to bit 7 of the next byte.
#include <bit>
#include <cmath>

#include "lsre/hal/dbc.hpp"

namespace lsre::hal {
namespace {

/// Frame bit positions of the signal, most significant first.
template <typename Visit>
void for_each_bit_msb_first(const DbcSignal& signal, Visit visit) noexcept {
  if (signal.byte_order == ByteOrder::little_endian) {
    for (int i = signal.length - 1; i >= 0; --i) visit(signal.start_bit + i);
    return;
  }
  int position = signal.start_bit;
  for (int i = 0; i < signal.length; ++i) {
    visit(position);
    position = position % 8 == 0 ? position + 15 : position - 1;
  }
}

std::uint64_t max_raw(int length) noexcept {
  return length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << length) - 1;
}

}  // namespace

bool fits(const DbcSignal& signal, std::size_t bytes) noexcept {
  bool inside = signal.length >= 1 && signal.length <= 64;
  for_each_bit_msb_first(signal, [&](int position) {
    inside = inside && position >= 0 && static_cast<std::size_t>(position / 8) < bytes;
  });
  return inside;
}

std::int64_t extract_raw(const DbcSignal& signal, std::span<const std::uint8_t> data) noexcept {
  std::uint64_t raw = 0;
  for_each_bit_msb_first(signal, [&](int position) {
    const auto byte = static_cast<std::size_t>(position / 8);
    const std::uint64_t bit = byte < data.size() ? (data[byte] >> (position % 8)) & 1U : 0U;
    raw = (raw << 1) | bit;
  });
  if (signal.is_signed && signal.length < 64 && (raw >> (signal.length - 1)) & 1U) {
    raw |= ~max_raw(signal.length);  // sign-extend
  }
  return static_cast<std::int64_t>(raw);
}

double decode(const DbcSignal& signal, std::span<const std::uint8_t> data) noexcept {
  const std::int64_t raw = extract_raw(signal, data);
  if (signal.value_type == SignalValueType::float32) {
    const auto bits = static_cast<std::uint32_t>(static_cast<std::uint64_t>(raw));
    return static_cast<double>(std::bit_cast<float>(bits)) * signal.factor + signal.offset;
  }
  if (signal.value_type == SignalValueType::float64) {
    return std::bit_cast<double>(static_cast<std::uint64_t>(raw)) * signal.factor + signal.offset;
  }
  const double value =
      signal.is_signed ? static_cast<double>(raw) : static_cast<double>(static_cast<std::uint64_t>(raw));
  return value * signal.factor + signal.offset;
}

bool encode(const DbcSignal& signal, double value, std::span<std::uint8_t> data) noexcept {
  if (!std::isfinite(value) || signal.factor == 0.0 || !fits(signal, data.size())) return false;
  const bool bounded = !(signal.minimum == 0.0 && signal.maximum == 0.0);
  if (bounded && (value < signal.minimum || value > signal.maximum)) return false;
  const double raw_value = std::round((value - signal.offset) / signal.factor);
  std::uint64_t raw = 0;
  if (signal.value_type == SignalValueType::float32) {
    raw = std::bit_cast<std::uint32_t>(static_cast<float>((value - signal.offset) / signal.factor));
  } else if (signal.value_type == SignalValueType::float64) {
    raw = std::bit_cast<std::uint64_t>((value - signal.offset) / signal.factor);
  } else if (signal.is_signed) {
    const double limit = std::ldexp(1.0, signal.length - 1);
    if (raw_value < -limit || raw_value >= limit) return false;
    raw = static_cast<std::uint64_t>(static_cast<std::int64_t>(raw_value)) & max_raw(signal.length);
  } else {
    if (raw_value < 0.0 || raw_value >= std::ldexp(1.0, signal.length)) return false;
    raw = static_cast<std::uint64_t>(raw_value);
  }
  int bit_index = signal.length - 1;  // most significant first
  for_each_bit_msb_first(signal, [&](int position) {
    const auto byte = static_cast<std::size_t>(position / 8);
    const auto mask = static_cast<std::uint8_t>(1U << (position % 8));
    if ((raw >> bit_index) & 1U) {
      data[byte] = static_cast<std::uint8_t>(data[byte] | mask);
    } else {
      data[byte] = static_cast<std::uint8_t>(data[byte] & ~mask);
    }
    --bit_index;
  });
  return true;
}

namespace {

bool selected_by(const DbcSignal& signal, std::int64_t raw) noexcept {
  if (signal.multiplex_ranges.empty()) return raw == signal.multiplex_value;
  for (const MultiplexRange& range : signal.multiplex_ranges) {
    if (raw >= range.first && raw <= range.last) return true;
  }
  return false;
}

// With extended multiplexing a multiplexor may itself be multiplexed: present
// only when its own multiplexor selects it. The parser refuses cycles; the
// depth bound keeps a hand-built database from recursing for ever.
bool present_within(const DbcMessage& message, const DbcSignal& signal, std::span<const std::uint8_t> data,
                    std::size_t depth) noexcept {
  if (signal.multiplexing != Multiplexing::multiplexed) return true;
  if (depth > message.signals.size()) return false;
  const DbcSignal* selector =
      signal.multiplexor_name.empty() ? message.multiplexor() : message.signal(signal.multiplexor_name);
  if (selector == nullptr || selector == &signal || !fits(*selector, data.size())) return false;
  return present_within(message, *selector, data, depth + 1) && selected_by(signal, extract_raw(*selector, data));
}

}  // namespace

bool is_present(const DbcMessage& message, const DbcSignal& signal, std::span<const std::uint8_t> data) noexcept {
  return present_within(message, signal, data, 0);
}

const DbcSignal* DbcMessage::signal(std::string_view signal_name) const noexcept {
  for (const DbcSignal& candidate : signals) {
    if (candidate.name == signal_name) return &candidate;
  }
  return nullptr;
}

const DbcSignal* DbcMessage::multiplexor() const noexcept {
  for (const DbcSignal& candidate : signals) {
    if (candidate.multiplexing == Multiplexing::multiplexor) return &candidate;
  }
  return nullptr;
}

const DbcMessage* DbcDatabase::message(std::uint32_t id, bool extended) const noexcept {
  for (const DbcMessage& candidate : messages) {
    if (candidate.id == id && candidate.extended == extended) return &candidate;
  }
  return nullptr;
}

const DbcMessage* DbcDatabase::message(std::string_view name) const noexcept {
  for (const DbcMessage& candidate : messages) {
    if (candidate.name == name) return &candidate;
  }
  return nullptr;
}

}  // namespace lsre::hal

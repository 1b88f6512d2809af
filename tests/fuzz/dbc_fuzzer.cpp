// The DBC parser on any text: it returns a database or throws DbcError, and
// every signal it accepts fits its message and keeps its range; a value
// encoded into a frame decodes back within one raw step.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "lsre/hal/dbc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  lsre::hal::DbcDatabase database;
  try {
    database = lsre::hal::parse_dbc(text, "fuzz.dbc");
  } catch (const lsre::hal::DbcError&) {
    return 0;  // refused by name: what the parser documents
  }
  for (const lsre::hal::DbcMessage& message : database.messages) {
    for (const lsre::hal::DbcSignal& signal : message.signals) {
      if (!lsre::hal::fits(signal, static_cast<std::size_t>(message.length))) std::abort();
      if (signal.minimum > signal.maximum || signal.factor == 0.0) std::abort();
      std::uint8_t frame[64] = {};
      const double value = signal.minimum;
      if (signal.value_type == lsre::hal::SignalValueType::integer &&
          lsre::hal::encode(signal, value, std::span<std::uint8_t>(frame, message.length))) {
        const double back = lsre::hal::decode(signal, std::span<const std::uint8_t>(frame, message.length));
        if (!(std::abs(back - value) <= std::abs(signal.factor))) std::abort();
      }
    }
  }
  return 0;
}

// DBC databases (the Vector CANdb format that describes CAN signals): the
// parsed form, the parser, and the signal codec. Used for the ego state coming
// from the vehicle (config/ego.dbc) and for lsre's own output frame
// (config/lsre_output.dbc).
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace lsre::hal {

/// A DBC file that cannot be used; the message is "source:line:column: problem".
class DbcError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ByteOrder {
  little_endian,  ///< "@1", Intel: start bit is the least significant bit
  big_endian,     ///< "@0", Motorola: start bit is the most significant bit (sawtooth numbering)
};

enum class Multiplexing {
  none,
  multiplexor,  ///< "M": selects which multiplexed signals are present
  multiplexed,  ///< "mN": present when its multiplexor's raw value is N (or in its SG_MUL_VAL_ ranges)
};

/// How a signal's raw bits are read (SIG_VALTYPE_).
enum class SignalValueType {
  integer,  ///< the default: raw bits as an integer, signed per '+'/'-'
  float32,  ///< SIG_VALTYPE_ 1: the 32 bits are an IEEE 754 single
  float64,  ///< SIG_VALTYPE_ 2: the 64 bits are an IEEE 754 double
};

/// One range of multiplexor values (inclusive) for which a signal is present.
struct MultiplexRange {
  std::int64_t first = 0;
  std::int64_t last = 0;
};

struct DbcSignal {
  std::string name;
  int start_bit = 0;
  int length = 0;  ///< 1..64 bits
  ByteOrder byte_order = ByteOrder::little_endian;
  bool is_signed = false;
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;  ///< physical range; minimum == maximum == 0 means unbounded, as DBC tools read it
  double maximum = 0.0;
  std::string unit;
  Multiplexing multiplexing = Multiplexing::none;
  std::int64_t multiplex_value = 0;  ///< for Multiplexing::multiplexed
  /// "mNM": multiplexed itself and the multiplexor of others (extended multiplexing).
  bool also_multiplexor = false;
  /// Extended multiplexing (SG_MUL_VAL_): the signal that selects this one,
  /// and the values for which it is present. Empty: the message's "M" signal
  /// and multiplex_value alone.
  std::string multiplexor_name;
  std::vector<MultiplexRange> multiplex_ranges;
  SignalValueType value_type = SignalValueType::integer;
  std::vector<std::string> receivers;
  std::map<std::int64_t, std::string> value_names;  ///< from VAL_
};

struct DbcMessage {
  std::uint32_t id = 0;  ///< 11- or 29-bit identifier
  bool extended = false;
  std::string name;
  int length = 0;  ///< bytes, 0..64
  std::string transmitter;
  std::vector<DbcSignal> signals;
  /// The message's attribute values (`BA_ "Name" BO_ id value;`) as written,
  /// strings without their quotes: "GenMsgCycleTime" -> "100".
  std::map<std::string, std::string> attributes;

  [[nodiscard]] const DbcSignal* signal(std::string_view signal_name) const noexcept;
  [[nodiscard]] const DbcSignal* multiplexor() const noexcept;
};

struct DbcDatabase {
  std::vector<DbcMessage> messages;
  /// What the file does that is odd but readable, "source:line:column: what
  /// was done": a VAL_ of a signal no message has, the signals of the
  /// VECTOR__INDEPENDENT_SIG_MSG pseudo-message (read past), a lower-case 'm'
  /// multiplexor. Readers log them; `lsre inspect FILE.dbc` prints them.
  std::vector<std::string> warnings;

  [[nodiscard]] const DbcMessage* message(std::uint32_t id, bool extended = false) const noexcept;
  [[nodiscard]] const DbcMessage* message(std::string_view name) const noexcept;
};

/// Parses DBC text; `source` names it in errors. Throws DbcError naming the
/// line and column. Sections lsre does not use (comments, attributes, signal
/// groups, ...) are read past, not interpreted.
DbcDatabase parse_dbc(std::string_view text, const std::string& source);

/// Reads and parses a DBC file. Throws DbcError.
DbcDatabase load_dbc(const std::string& path);

/// The signal's raw bits from a frame's data, sign-extended when signed.
/// Bits beyond the data read as zero; check fits() first.
[[nodiscard]] std::int64_t extract_raw(const DbcSignal& signal, std::span<const std::uint8_t> data) noexcept;

/// Whether every bit of the signal lies inside `bytes` bytes of data.
[[nodiscard]] bool fits(const DbcSignal& signal, std::size_t bytes) noexcept;

/// raw * factor + offset; for float signals the raw bits as IEEE 754.
[[nodiscard]] double decode(const DbcSignal& signal, std::span<const std::uint8_t> data) noexcept;

/// Writes the physical `value` (rounded to the nearest raw step) into `data`.
/// Returns false, leaving `data` unchanged, when the raw value does not fit
/// the signal's bits or the value is outside [minimum, maximum].
bool encode(const DbcSignal& signal, double value, std::span<std::uint8_t> data) noexcept;

/// Whether `signal` is present in this frame: always, unless multiplexed;
/// then when its multiplexor is present and holds a value it is selected by.
[[nodiscard]] bool is_present(const DbcMessage& message, const DbcSignal& signal,
                              std::span<const std::uint8_t> data) noexcept;

}  // namespace lsre::hal

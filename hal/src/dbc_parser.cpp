// The DBC parser (see dbc.hpp): a tokenizer that keeps line and column, and
// a recursive-descent reader of the statements lsre needs (BO_, SG_, VAL_,
// BA_ of messages, SG_MUL_VAL_, SIG_VALTYPE_); every other statement is read
// past to its end. It accepts what cantools accepts in its normal mode, and
// says in DbcDatabase::warnings where a file is odd.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>

#include "lsre/hal/can_frame.hpp"
#include "lsre/hal/dbc.hpp"
#include "number_text.hpp"

namespace lsre::hal {
namespace {

struct Token {
  enum class Kind { identifier, number, string, symbol, end };
  Kind kind = Kind::end;
  std::string text;
  int line = 0;
  int column = 0;
};

class Lexer {
 public:
  Lexer(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  Token next() {
    skip_space();
    Token token;
    token.line = line_;
    token.column = column_;
    if (position_ >= text_.size()) return token;
    const char c = text_[position_];
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      token.kind = Token::Kind::identifier;
      while (position_ < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[position_])) || text_[position_] == '_')) {
        token.text += advance();
      }
    } else if (std::isdigit(static_cast<unsigned char>(c)) || (c == '.' && next_is_digit())) {
      token.kind = Token::Kind::number;
      read_number(token.text);
    } else if (c == '"') {
      token.kind = Token::Kind::string;
      advance();
      while (position_ < text_.size() && text_[position_] != '"') {
        if (text_[position_] == '\\' && position_ + 1 < text_.size()) advance();
        token.text += advance();
      }
      if (position_ >= text_.size()) fail(token.line, token.column, "string is not closed");
      advance();
    } else if (std::string_view(":|@+-()[],;").find(c) != std::string_view::npos) {
      token.kind = Token::Kind::symbol;
      token.text = advance();
    } else {
      fail(line_, column_, std::string("unexpected character '") + c + "'");
    }
    return token;
  }

  [[noreturn]] void fail(int line, int column, const std::string& problem) const {
    throw DbcError(source_ + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + problem);
  }

 private:
  char advance() {
    const char c = text_[position_++];
    if (c == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    return c;
  }
  bool next_is_digit() const {
    return position_ + 1 < text_.size() && std::isdigit(static_cast<unsigned char>(text_[position_ + 1]));
  }
  // Blanks, and `//` comments to the end of their line (some tools write them).
  void skip_space() {
    while (position_ < text_.size()) {
      if (std::isspace(static_cast<unsigned char>(text_[position_]))) {
        advance();
      } else if (text_.compare(position_, 2, "//") == 0) {
        while (position_ < text_.size() && text_[position_] != '\n') advance();
      } else {
        return;
      }
    }
  }
  void read_number(std::string& out) {
    while (position_ < text_.size()) {
      const char c = text_[position_];
      const bool exponent_sign = (c == '+' || c == '-') && !out.empty() && (out.back() == 'e' || out.back() == 'E');
      if (std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == 'e' || c == 'E' || exponent_sign) {
        out += advance();
      } else {
        break;
      }
    }
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t position_ = 0;
  int line_ = 1;
  int column_ = 1;
};

/// Statements that lsre reads past: everything up to their ';'.
const std::set<std::string>& skipped_statements() {
  static const std::set<std::string> names = {"CM_",
                                              "BA_DEF_",
                                              "BA_DEF_DEF_",
                                              "VAL_TABLE_",
                                              "SIG_GROUP_",
                                              "BO_TX_BU_",
                                              "EV_",
                                              "ENVVAR_DATA_",
                                              "SGTYPE_",
                                              "BA_DEF_SGTYPE_",
                                              "BA_SGTYPE_",
                                              "SIG_TYPE_REF_",
                                              "SIGTYPE_VALTYPE_",
                                              "BA_DEF_REL_",
                                              "BA_REL_",
                                              "BA_DEF_DEF_REL_",
                                              "BU_SG_REL_",
                                              "BU_EV_REL_",
                                              "BU_BO_REL_",
                                              "CAT_DEF_",
                                              "CAT_",
                                              "FILTER"};
  return names;
}

/// The keywords that start a statement: a node list or a BS_ section runs
/// until one of them.
bool is_statement_keyword(const std::string& word) {
  static const std::set<std::string> own = {"VERSION", "NS_",  "BS_", "BU_",         "BO_",
                                            "SG_",     "VAL_", "BA_", "SG_MUL_VAL_", "SIG_VALTYPE_"};
  return own.count(word) != 0 || skipped_statements().count(word) != 0;
}

/// The pseudo-message Vector's tools keep signals in that belong to no message.
constexpr std::string_view kIndependentSignals = "VECTOR__INDEPENDENT_SIG_MSG";

class Parser {
 public:
  Parser(std::string_view text, std::string source) : source_(std::move(source)), lexer_(text, source_) { shift(); }

  DbcDatabase parse() {
    while (current_.kind != Token::Kind::end) statement();
    check_multiplexing();
    return std::move(database_);
  }

 private:
  void shift() { current_ = lexer_.next(); }
  void warn(const Token& at, const std::string& what) {
    database_.warnings.push_back(source_ + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": " +
                                 what);
  }
  bool at_symbol(const char* symbol) const { return current_.kind == Token::Kind::symbol && current_.text == symbol; }
  [[noreturn]] void fail_here(const std::string& problem) const {
    lexer_.fail(current_.line, current_.column, problem);
  }
  std::string describe(const Token& token) const {
    return token.kind == Token::Kind::end ? "the end of the file" : "'" + token.text + "'";
  }

  void expect_symbol(const char* symbol, const char* what) {
    if (current_.kind != Token::Kind::symbol || current_.text != symbol) {
      fail_here(std::string("expected '") + symbol + "' " + what + ", got " + describe(current_));
    }
    shift();
  }
  std::string expect_identifier(const char* what) {
    if (current_.kind != Token::Kind::identifier)
      fail_here(std::string("expected ") + what + ", got " + describe(current_));
    std::string text = current_.text;
    shift();
    return text;
  }
  std::string expect_string(const char* what) {
    if (current_.kind != Token::Kind::string)
      fail_here(std::string("expected ") + what + " in quotes, got " + describe(current_));
    std::string text = current_.text;
    shift();
    return text;
  }
  /// A number with an optional sign token before it.
  double expect_number(const char* what) {
    bool negative = false;
    if (current_.kind == Token::Kind::symbol && (current_.text == "-" || current_.text == "+")) {
      negative = current_.text == "-";
      shift();
    }
    if (current_.kind != Token::Kind::number)
      fail_here(std::string("expected ") + what + ", got " + describe(current_));
    double value = 0.0;
    const auto [end, error] = std::from_chars(current_.text.data(), current_.text.data() + current_.text.size(), value);
    if (error != std::errc() || end != current_.text.data() + current_.text.size()) {
      fail_here(std::string("'") + current_.text + "' is not a number (" + what + ")");
    }
    shift();
    return negative ? -value : value;
  }
  std::int64_t expect_integer(const char* what, std::int64_t minimum, std::int64_t maximum) {
    const Token at = current_;
    const double value = expect_number(what);
    if (value != std::floor(value) || value < static_cast<double>(minimum) || value > static_cast<double>(maximum)) {
      lexer_.fail(
          at.line, at.column,
          std::string(what) + " must be an integer in " + std::to_string(minimum) + ".." + std::to_string(maximum));
    }
    return static_cast<std::int64_t>(value);
  }

  void statement() {
    if (current_.kind != Token::Kind::identifier) fail_here("expected a keyword, got " + describe(current_));
    const std::string keyword = current_.text;
    if (keyword == "VERSION") {
      shift();
      expect_string("the version");
    } else if (keyword == "NS_") {
      shift();
      expect_symbol(":", "after NS_");
      // The list of new symbols runs until the next section.
      while (current_.kind == Token::Kind::identifier && current_.text != "BS_" && current_.text != "BU_" &&
             current_.text != "BO_") {
        shift();
      }
    } else if (keyword == "BS_" || keyword == "BU_") {
      shift();
      expect_symbol(":", "after the section name");
      // The node names (or BS_'s bit timing) may run over several lines, up to the next statement.
      while (current_.kind != Token::Kind::end &&
             !(current_.kind == Token::Kind::identifier && is_statement_keyword(current_.text))) {
        shift();
      }
    } else if (keyword == "BO_") {
      message();
    } else if (keyword == "SG_") {
      if (database_.messages.empty() && !in_independent_signals_) {
        fail_here("SG_ before any BO_: a signal must follow its message");
      }
      signal();
    } else if (keyword == "VAL_") {
      value_names();
    } else if (keyword == "BA_") {
      attribute();
    } else if (keyword == "SG_MUL_VAL_") {
      multiplex_values();
    } else if (keyword == "SIG_VALTYPE_") {
      signal_value_type();
    } else if (skipped_statements().count(keyword) != 0) {
      skip_to_semicolon(keyword);
    } else {
      fail_here("unknown keyword '" + keyword + "'");
    }
  }

  void skip_to_semicolon(const std::string& keyword) {
    while (current_.kind != Token::Kind::end && !(current_.kind == Token::Kind::symbol && current_.text == ";"))
      shift();
    if (current_.kind == Token::Kind::end) fail_here(keyword + " statement has no closing ';'");
    shift();
  }

  /// BA_ "Name" BO_ id value; is kept on its message (the output DBC's cycle
  /// time and E2E settings); attributes of the network, nodes and signals,
  /// and of messages no BO_ defines, are read past.
  void attribute() {
    shift();  // BA_
    const std::string name = expect_string("the attribute name");
    if (current_.kind == Token::Kind::identifier && current_.text == "BO_") {
      shift();
      const auto raw_id = static_cast<std::uint64_t>(expect_integer("the message id", 0, 0xFFFFFFFF));
      std::string value;
      if (current_.kind == Token::Kind::symbol && (current_.text == "-" || current_.text == "+")) {
        if (current_.text == "-") value = "-";
        shift();
      }
      if (current_.kind != Token::Kind::number && (current_.kind != Token::Kind::string || !value.empty())) {
        fail_here("expected the value of attribute \"" + name + "\", got " + describe(current_));
      }
      value += current_.text;
      shift();
      const bool extended = (raw_id & 0x80000000U) != 0;
      const auto id = static_cast<std::uint32_t>(raw_id & 0x1FFFFFFFU);
      for (DbcMessage& message : database_.messages) {
        if (message.id == id && message.extended == extended) message.attributes[name] = value;
      }
    }
    skip_to_semicolon("BA_");
  }

  void message() {
    shift();  // BO_
    const Token at = current_;
    const auto raw_id = static_cast<std::uint64_t>(expect_integer("the message id", 0, 0xFFFFFFFF));
    DbcMessage message;
    message.extended = (raw_id & 0x80000000U) != 0;
    message.id = static_cast<std::uint32_t>(raw_id & 0x1FFFFFFFU);
    if (!message.extended && message.id > 0x7FF) {
      lexer_.fail(at.line, at.column,
                  "standard id " + std::to_string(message.id) + " exceeds 0x7FF (extended ids set bit 31)");
    }
    message.name = expect_identifier("the message name");
    expect_symbol(":", "after the message name");
    const Token length_at = current_;
    message.length = static_cast<int>(expect_integer("the message length", 0, 64));
    if (!is_can_data_length(message.length)) {
      lexer_.fail(length_at.line, length_at.column,
                  "message '" + message.name + "': " + std::to_string(message.length) +
                      " bytes is not a CAN data length (0..8, or CAN FD's 12, 16, 20, 24, 32, 48, 64)");
    }
    message.transmitter = expect_identifier("the transmitting node");
    in_independent_signals_ = message.name == kIndependentSignals;
    if (in_independent_signals_) {
      warn(at, std::string(kIndependentSignals) + ": signals of no message, read past");
      return;
    }
    if (database_.message(message.id, message.extended) != nullptr) {
      lexer_.fail(at.line, at.column, "message id " + std::to_string(message.id) + " is defined twice");
    }
    database_.messages.push_back(std::move(message));
  }

  void signal() {
    const int line = current_.line;
    shift();  // SG_
    const Token at = current_;
    DbcSignal signal;
    signal.name = expect_identifier("the signal name");
    if (current_.kind == Token::Kind::identifier) multiplex_indicator(signal);
    expect_symbol(":", "after the signal name");
    signal.start_bit = static_cast<int>(expect_integer("the start bit", 0, 511));
    expect_symbol("|", "between start bit and length");
    signal.length = static_cast<int>(expect_integer("the signal length", 1, 64));
    expect_symbol("@", "before the byte order");
    const std::int64_t order = expect_integer("the byte order (0 Motorola, 1 Intel)", 0, 1);
    signal.byte_order = order == 1 ? ByteOrder::little_endian : ByteOrder::big_endian;
    if (current_.kind != Token::Kind::symbol || (current_.text != "+" && current_.text != "-")) {
      fail_here("expected '+' (unsigned) or '-' (signed) after the byte order, got " + describe(current_));
    }
    signal.is_signed = current_.text == "-";
    shift();
    expect_symbol("(", "before factor and offset");
    signal.factor = expect_number("the factor");
    expect_symbol(",", "between factor and offset");
    signal.offset = expect_number("the offset");
    expect_symbol(")", "after the offset");
    expect_symbol("[", "before the range");
    signal.minimum = expect_number("the minimum");
    expect_symbol("|", "between minimum and maximum");
    signal.maximum = expect_number("the maximum");
    expect_symbol("]", "after the range");
    signal.unit = expect_string("the unit");
    while (current_.kind == Token::Kind::identifier && current_.line == line) {
      signal.receivers.push_back(current_.text);
      shift();
      if (current_.kind == Token::Kind::symbol && current_.text == ",") shift();
    }
    if (signal.factor == 0.0) lexer_.fail(at.line, at.column, "signal '" + signal.name + "' has factor 0");
    if (signal.minimum > signal.maximum) {
      lexer_.fail(at.line, at.column,
                  "signal '" + signal.name + "': its minimum " + number_text(signal.minimum) +
                      " is above its maximum " + number_text(signal.maximum));
    }
    if (in_independent_signals_) return;
    DbcMessage& message = database_.messages.back();
    if (!fits(signal, static_cast<std::size_t>(message.length))) {
      lexer_.fail(at.line, at.column,
                  "signal '" + signal.name + "' (start bit " + std::to_string(signal.start_bit) + ", " +
                      std::to_string(signal.length) + " bits) does not fit the " + std::to_string(message.length) +
                      "-byte message '" + message.name + "'");
    }
    if (message.signal(signal.name) != nullptr) {
      lexer_.fail(at.line, at.column,
                  "signal '" + signal.name + "' is defined twice in message '" + message.name + "'");
    }
    message.signals.push_back(std::move(signal));
  }

  void multiplex_indicator(DbcSignal& signal) {
    const std::string& text = current_.text;
    if (text == "M") {
      signal.multiplexing = Multiplexing::multiplexor;
    } else if (text == "m") {
      warn(current_, "signal '" + signal.name + "': lower-case 'm' read as the multiplexor 'M'");
      signal.multiplexing = Multiplexing::multiplexor;
    } else if (text.size() >= 2 && text[0] == 'm' && std::isdigit(static_cast<unsigned char>(text[1]))) {
      std::size_t digits = 1;
      while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
      if (digits != text.size() && text.substr(digits) != "M") fail_here("bad multiplex indicator '" + text + "'");
      if (digits > 19) fail_here("multiplex value '" + text + "' is too large");
      signal.multiplexing = Multiplexing::multiplexed;
      signal.also_multiplexor = digits != text.size();  // "m3M": extended multiplexing
      signal.multiplex_value = std::stoll(text.substr(1, digits - 1));
    } else {
      fail_here("expected ':' or a multiplex indicator (M, mN) after the signal name, got '" + text + "'");
    }
    shift();
  }

  /// The signal `name` of message `raw_id` (bit 31: extended), or null.
  DbcSignal* find_signal(std::uint64_t raw_id, const std::string& name) {
    for (DbcMessage& candidate : database_.messages) {
      if (candidate.id != (raw_id & 0x1FFFFFFFU) || candidate.extended != ((raw_id & 0x80000000U) != 0)) continue;
      for (DbcSignal& signal : candidate.signals) {
        if (signal.name == name) return &signal;
      }
    }
    return nullptr;
  }

  /// The signal a statement names, or null after a warning that the statement is read past.
  DbcSignal* named_signal(const Token& at, const char* statement, std::uint64_t raw_id, const std::string& name) {
    DbcSignal* signal = find_signal(raw_id, name);
    if (signal == nullptr) {
      warn(at, std::string(statement) + " for unknown signal '" + name + "' of message " + std::to_string(raw_id) +
                   ": read past");
    }
    return signal;
  }

  void value_names() {
    shift();  // VAL_
    const Token at = current_;
    if (current_.kind == Token::Kind::identifier) {  // value names of an environment variable
      skip_to_semicolon("VAL_");
      return;
    }
    const auto raw_id = static_cast<std::uint64_t>(expect_integer("the message id", 0, 0xFFFFFFFF));
    const std::string signal_name = expect_identifier("the signal name");
    std::map<std::int64_t, std::string> names;
    while (!at_symbol(";")) {
      const std::int64_t value = expect_integer("a raw value", INT64_MIN / 2, INT64_MAX / 2);
      names[value] = expect_string("the value's description");
    }
    shift();
    DbcSignal* signal = named_signal(at, "VAL_", raw_id, signal_name);
    if (signal != nullptr) signal->value_names = std::move(names);
  }

  /// SG_MUL_VAL_ id signal multiplexor first-last, ...; (extended multiplexing).
  void multiplex_values() {
    shift();  // SG_MUL_VAL_
    const Token at = current_;
    const auto raw_id = static_cast<std::uint64_t>(expect_integer("the message id", 0, 0xFFFFFFFF));
    const std::string signal_name = expect_identifier("the signal name");
    const std::string multiplexor_name = expect_identifier("the multiplexor's name");
    std::vector<MultiplexRange> ranges;
    while (!at_symbol(";")) {
      MultiplexRange range;
      const Token range_at = current_;
      range.first = expect_integer("the range's first value", 0, INT64_MAX / 2);
      expect_symbol("-", "between a range's first and last value");
      range.last = expect_integer("the range's last value", 0, INT64_MAX / 2);
      if (range.last < range.first)
        lexer_.fail(range_at.line, range_at.column, "multiplex range ends before it starts");
      ranges.push_back(range);
      if (at_symbol(",")) shift();
    }
    shift();
    DbcSignal* signal = named_signal(at, "SG_MUL_VAL_", raw_id, signal_name);
    if (signal == nullptr) return;
    if (signal->multiplexing != Multiplexing::multiplexed) {
      lexer_.fail(at.line, at.column, "SG_MUL_VAL_ for signal '" + signal_name + "', which is not multiplexed (mN)");
    }
    signal->multiplexor_name = multiplexor_name;
    signal->multiplex_ranges = std::move(ranges);
  }

  /// SIG_VALTYPE_ id signal : 1 (float) or 2 (double);
  void signal_value_type() {
    shift();  // SIG_VALTYPE_
    const Token at = current_;
    const auto raw_id = static_cast<std::uint64_t>(expect_integer("the message id", 0, 0xFFFFFFFF));
    const std::string signal_name = expect_identifier("the signal name");
    if (at_symbol(":")) shift();
    const std::int64_t type = expect_integer("the value type (0 integer, 1 float, 2 double)", 0, 2);
    expect_symbol(";", "after SIG_VALTYPE_");
    DbcSignal* signal = named_signal(at, "SIG_VALTYPE_", raw_id, signal_name);
    if (signal == nullptr) return;
    const int bits = type == 1 ? 32 : 64;
    if (type != 0 && signal->length != bits) {
      lexer_.fail(at.line, at.column,
                  "signal '" + signal_name + "' is " + std::to_string(signal->length) + " bits, but SIG_VALTYPE_ " +
                      std::to_string(type) + " makes it a " + std::to_string(bits) + "-bit IEEE 754 value");
    }
    signal->value_type =
        type == 0 ? SignalValueType::integer : (type == 1 ? SignalValueType::float32 : SignalValueType::float64);
  }

  void check_multiplexing() const {
    for (const DbcMessage& message : database_.messages) {
      const bool has_multiplexed = std::any_of(message.signals.begin(), message.signals.end(), [](const DbcSignal& s) {
        return s.multiplexing == Multiplexing::multiplexed;
      });
      const auto multiplexors = std::count_if(message.signals.begin(), message.signals.end(), [](const DbcSignal& s) {
        return s.multiplexing == Multiplexing::multiplexor;
      });
      const bool all_named = std::all_of(message.signals.begin(), message.signals.end(), [](const DbcSignal& s) {
        return s.multiplexing != Multiplexing::multiplexed || !s.multiplexor_name.empty();
      });
      if (multiplexors > 1 || (has_multiplexed && multiplexors == 0 && !all_named)) {
        throw DbcError(source_ + ": message '" + message.name +
                       (multiplexors > 1 ? "' has more than one multiplexor (M)"
                                         : "' has multiplexed signals but no multiplexor (M)"));
      }
      check_extended_multiplexing(message);
    }
  }

  // Each SG_MUL_VAL_ multiplexor is a multiplexor ("M" or "mNM") of the same
  // message, and following them never comes back to a signal (no cycle).
  void check_extended_multiplexing(const DbcMessage& message) const {
    for (const DbcSignal& signal : message.signals) {
      if (signal.multiplexor_name.empty()) continue;
      const DbcSignal* selector = message.signal(signal.multiplexor_name);
      if (selector == nullptr || !(selector->multiplexing == Multiplexing::multiplexor || selector->also_multiplexor)) {
        throw DbcError(source_ + ": message '" + message.name + "': signal '" + signal.name + "' is multiplexed by '" +
                       signal.multiplexor_name +
                       "' (SG_MUL_VAL_), which is not a multiplexor (M or mNM) of the message");
      }
      const DbcSignal* walker = &signal;
      for (std::size_t steps = 0; walker != nullptr && walker->multiplexing == Multiplexing::multiplexed; ++steps) {
        if (steps > message.signals.size()) {
          throw DbcError(source_ + ": message '" + message.name + "': the multiplexors of signal '" + signal.name +
                         "' form a cycle");
        }
        walker = walker->multiplexor_name.empty() ? message.multiplexor() : message.signal(walker->multiplexor_name);
      }
    }
  }
  std::string source_;  // before lexer_, which keeps a reference to it
  Lexer lexer_;
  Token current_;
  DbcDatabase database_;
  bool in_independent_signals_ = false;  // the SG_ lines that follow belong to no message
};

}  // namespace

DbcDatabase parse_dbc(std::string_view text, const std::string& source) {
  Parser parser(text, source);
  return parser.parse();
}

DbcDatabase load_dbc(const std::string& path) {
  std::ifstream stream(path);
  if (!stream) throw DbcError(path + ": cannot open");
  std::ostringstream text;
  text << stream.rdbuf();
  return parse_dbc(text.str(), path);
}

}  // namespace lsre::hal

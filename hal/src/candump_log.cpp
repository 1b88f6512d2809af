// candump logs (see candump_log.hpp).
#include "lsre/hal/candump_log.hpp"

#include <cctype>
#include <cstdio>
#include <stdexcept>

namespace lsre::hal {
namespace {

constexpr std::uint32_t kErrorFlag = 0x20000000U;  // CAN_ERR_FLAG in a printed 8-digit id
constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;
// The latest second whose nanoseconds still fit an int64 (the year 2262).
constexpr std::int64_t kLatestSecond = 9'223'372'035;
constexpr std::size_t kErrorFrameLength = 8;  // CAN_ERR_DLC: the kernel's error frames carry 8 bytes

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

constexpr const char* kNotATimestamp = "is not (seconds.fraction)";
constexpr const char* kTimestampTooLate = "is after 2262 (the latest second whose nanoseconds an int64 holds)";

/// "(seconds.fraction)" into nanoseconds, exactly (no floating point); null,
/// or what is wrong with the text.
const char* parse_timestamp(std::string_view text, std::int64_t& nanoseconds) {
  if (text.size() < 3 || text.front() != '(' || text.back() != ')') return kNotATimestamp;
  text = text.substr(1, text.size() - 2);
  const std::size_t dot = text.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == text.size() || text.size() - dot - 1 > 9) {
    return kNotATimestamp;
  }
  std::int64_t seconds = 0;
  bool too_late = false;
  for (char c : text.substr(0, dot)) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return kNotATimestamp;
    if (!too_late) seconds = seconds * 10 + (c - '0');
    too_late = too_late || seconds > kLatestSecond;  // stop multiplying before it overflows
  }
  std::int64_t fraction = 0;
  int digits = 0;
  for (char c : text.substr(dot + 1)) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return kNotATimestamp;
    fraction = fraction * 10 + (c - '0');
    ++digits;
  }
  if (too_late) return kTimestampTooLate;
  for (; digits < 9; ++digits) fraction *= 10;
  nanoseconds = seconds * kNanosecondsPerSecond + fraction;
  return nullptr;
}

/// Hex data bytes, optionally separated by '.', into frame.data.
bool parse_data(std::string_view text, CanFrame& frame, std::size_t max_bytes, std::string& problem) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= text.size() || hex_value(text[i]) < 0 || hex_value(text[i + 1]) < 0) {
      problem = "data '" + std::string(text) + "' is not pairs of hex digits";
      return false;
    }
    if (count == max_bytes) {
      problem = "more than " + std::to_string(max_bytes) + " data bytes";
      return false;
    }
    frame.data[count++] = static_cast<std::uint8_t>(hex_value(text[i]) * 16 + hex_value(text[i + 1]));
    i += 2;
  }
  frame.length = static_cast<std::uint8_t>(count);
  return true;
}

bool parse_frame(std::string_view text, CanFrame& frame, std::string& problem) {
  const std::size_t hash = text.find('#');
  if (hash == std::string_view::npos) {
    problem = "no '#' between id and data";
    return false;
  }
  const std::string_view id_text = text.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    problem = "id '" + std::string(id_text) + "' must have 3 (standard) or 8 (extended) hex digits";
    return false;
  }
  std::uint32_t id = 0;
  for (char c : id_text) {
    if (hex_value(c) < 0) {
      problem = "id '" + std::string(id_text) + "' is not hexadecimal";
      return false;
    }
    id = id * 16 + static_cast<std::uint32_t>(hex_value(c));
  }
  frame.extended = id_text.size() == 8;
  frame.error = frame.extended && (id & kErrorFlag) != 0;
  frame.id = frame.extended ? (id & 0x1FFFFFFFU) : id;
  if (!frame.extended && id > 0x7FF) {
    problem = "standard id " + std::string(id_text) + " exceeds 7FF";
    return false;
  }

  std::string_view rest = text.substr(hash + 1);
  if (!rest.empty() && rest.front() == '#') {  // CAN FD: flags nibble, then up to 64 bytes
    if (rest.size() < 2 || hex_value(rest[1]) < 0) {
      problem = "CAN FD frame without its flags digit after '##'";
      return false;
    }
    frame.fd = true;
    frame.fd_flags = static_cast<std::uint8_t>(hex_value(rest[1]));
    if (!parse_data(rest.substr(2), frame, 64, problem)) return false;
    if (!is_can_data_length(frame.length)) {
      problem = "CAN FD frame of " + std::to_string(frame.length) +
                " bytes (a CAN FD frame carries 0..8, 12, 16, 20, 24, 32, 48 or 64)";
      return false;
    }
    return true;
  }
  if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {  // remote request, optional length
    frame.remote = true;
    if (rest.size() == 2 && rest[1] >= '0' && rest[1] <= '8') {
      frame.length = static_cast<std::uint8_t>(rest[1] - '0');
    } else if (rest.size() != 1) {
      problem = "remote request '" + std::string(rest) + "' must be R or R0..R8";
      return false;
    }
    return true;
  }
  const std::size_t underscore = rest.find('_');  // classic frame with a DLC above 8: "..._9" to "..._F"
  if (underscore != std::string_view::npos) rest = rest.substr(0, underscore);
  if (!parse_data(rest, frame, 8, problem)) return false;
  if (frame.error && frame.length != kErrorFrameLength) {
    problem = "error frame of " + std::to_string(frame.length) + " bytes (error frames carry 8)";
    return false;
  }
  return true;
}

}  // namespace

std::optional<CandumpRecord> parse_candump_line(std::string_view line, std::string& problem) {
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n' || line.back() == ' ')) line.remove_suffix(1);
  const std::size_t first_space = line.find(' ');
  const std::size_t second_space =
      first_space == std::string_view::npos ? first_space : line.find(' ', first_space + 1);
  if (second_space == std::string_view::npos) {
    problem = "expected '(timestamp) interface frame'";
    return std::nullopt;
  }
  CandumpRecord record;
  if (const char* wrong = parse_timestamp(line.substr(0, first_space), record.frame.timestamp_ns)) {
    problem = "timestamp '" + std::string(line.substr(0, first_space)) + "' " + wrong;
    return std::nullopt;
  }
  record.interface = std::string(line.substr(first_space + 1, second_space - first_space - 1));
  const std::string_view frame_text = line.substr(second_space + 1);
  if (frame_text.find(' ') != std::string_view::npos) {
    problem = "unexpected text after the frame";
    return std::nullopt;
  }
  if (!parse_frame(frame_text, record.frame, problem)) return std::nullopt;
  return record;
}

std::string format_candump_line(const CandumpRecord& record) {
  const CanFrame& frame = record.frame;
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "(%lld.%06lld) ",
                static_cast<long long>(frame.timestamp_ns / kNanosecondsPerSecond),
                static_cast<long long>(frame.timestamp_ns % kNanosecondsPerSecond / 1000));
  std::string line = buffer;
  line += record.interface + " ";
  if (frame.extended || frame.error) {
    std::snprintf(buffer, sizeof(buffer), "%08X", frame.id | (frame.error ? kErrorFlag : 0U));
  } else {
    std::snprintf(buffer, sizeof(buffer), "%03X", frame.id);
  }
  line += buffer;
  line += '#';
  if (frame.fd) {
    std::snprintf(buffer, sizeof(buffer), "#%X", frame.fd_flags & 0xF);
    line += buffer;
  } else if (frame.remote) {
    line += 'R';
    if (frame.length > 0) line += static_cast<char>('0' + frame.length);
    return line;
  }
  for (std::size_t i = 0; i < frame.length; ++i) {
    std::snprintf(buffer, sizeof(buffer), "%02X", frame.data[i]);
    line += buffer;
  }
  return line;
}

CandumpLogReader::CandumpLogReader(const std::string& path) : stream_(path) {
  if (!stream_) throw std::runtime_error(path + ": cannot open the candump log");
}

bool CandumpLogReader::next(CandumpRecord& record) {
  std::string line;
  while (std::getline(stream_, line)) {
    ++line_number_;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines are not frames, nor errors
    std::string problem;
    if (auto parsed = parse_candump_line(line, problem)) {
      record = std::move(*parsed);
      ++frames_read_;
      return true;
    }
    skipped_.push_back({line_number_, problem});
  }
  return false;
}

CandumpLogWriter::CandumpLogWriter(const std::string& path) : path_(path), stream_(path, std::ios::trunc) {
  if (!stream_) throw std::runtime_error(path + ": cannot create the candump log");
}

void CandumpLogWriter::write(const CandumpRecord& record) {
  stream_ << format_candump_line(record) << '\n';
  if (!stream_) throw std::runtime_error(path_ + ": write failed");
}

void CandumpLogWriter::flush() {
  stream_.flush();
  if (!stream_) throw std::runtime_error(path_ + ": flush failed");
}

}  // namespace lsre::hal

// candump log files: the `candump -l` format of can-utils, one frame a line:
//   (1436509052.249713) can0 123#DEADBEEF         classic data frame
//   (1436509052.249713) can0 12345678#R           extended id, remote request
//   (1436509052.249713) can0 123##3112233         CAN FD, flags nibble 3, then data
//   (1436509052.249713) can0 20000080#0000000000000000   error frame (CAN_ERR_FLAG set)
// Used for clips' can.log (docs/architecture.md section 6), for replay and for recording.
// A line that cannot be parsed is counted and skipped with its line number,
// never fatal, and never turned into a frame.
#pragma once

#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lsre/hal/can_frame.hpp"

namespace lsre::hal {

struct CandumpRecord {
  CanFrame frame;
  std::string interface;
};

/// One line of a candump log; empty with `problem` set when it is not one.
std::optional<CandumpRecord> parse_candump_line(std::string_view line, std::string& problem);

/// The candump -l line for `record` (no newline).
std::string format_candump_line(const CandumpRecord& record);

struct SkippedLine {
  std::size_t line_number = 0;  ///< 1-based
  std::string problem;
};

/// Reads a candump log frame by frame (lockstep); a replay source paces the
/// frames by their timestamps on top of this.
class CandumpLogReader {
 public:
  /// Throws std::runtime_error naming the path when the file cannot be opened.
  explicit CandumpLogReader(const std::string& path);

  /// The next frame; false at the end of the file.
  bool next(CandumpRecord& record);

  [[nodiscard]] const std::vector<SkippedLine>& skipped() const noexcept { return skipped_; }
  [[nodiscard]] std::size_t frames_read() const noexcept { return frames_read_; }

 private:
  std::ifstream stream_;
  std::size_t line_number_ = 0;
  std::size_t frames_read_ = 0;
  std::vector<SkippedLine> skipped_;
};

/// Writes a candump log (recording). Throws std::runtime_error on I/O errors.
class CandumpLogWriter {
 public:
  explicit CandumpLogWriter(const std::string& path);
  void write(const CandumpRecord& record);
  void flush();

 private:
  std::string path_;
  std::ofstream stream_;
};

}  // namespace lsre::hal

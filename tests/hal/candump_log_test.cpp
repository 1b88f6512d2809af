// candump logs: every frame form of `candump -l` (classic, extended, remote,
// CAN FD, error frames), exact timestamps, garbage skipped with its line
// number and never turned into a frame, and write-then-read round trips.
#include "lsre/hal/candump_log.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <array>
#include <filesystem>
#include <random>

namespace lsre::hal {
namespace {

const std::string kSampleLog = std::string(LSRE_TEST_DATA_DIR) + "/candump/sample.log";

std::vector<CandumpRecord> read_all(CandumpLogReader& reader) {
  std::vector<CandumpRecord> records;
  CandumpRecord record;
  while (reader.next(record)) records.push_back(record);
  return records;
}

TEST(CandumpLog, ReadsEveryFrameFormAndSkipsGarbageWithLineNumbers) {
  CandumpLogReader reader(kSampleLog);
  const std::vector<CandumpRecord> records = read_all(reader);
  ASSERT_EQ(records.size(), 8U);

  const CanFrame& classic = records[0].frame;
  EXPECT_EQ(records[0].interface, "vcan0");
  EXPECT_EQ(classic.timestamp_ns, 1436509052249713000LL);
  EXPECT_EQ(classic.id, 0x044U);
  EXPECT_FALSE(classic.extended);
  ASSERT_EQ(classic.length, 5);
  EXPECT_EQ(classic.data[0], 0x2A);
  EXPECT_EQ(classic.data[4], 0xBA);

  EXPECT_TRUE(records[1].frame.extended);
  EXPECT_TRUE(records[1].frame.remote);
  EXPECT_EQ(records[1].frame.id, 0x12345678U);
  EXPECT_TRUE(records[2].frame.remote);
  EXPECT_EQ(records[2].frame.length, 8);

  const CanFrame& fd = records[3].frame;
  EXPECT_TRUE(fd.fd);
  EXPECT_EQ(fd.fd_flags, CanFrame::kBitRateSwitch | CanFrame::kErrorStateIndicator);
  EXPECT_EQ(fd.length, 16);
  EXPECT_EQ(fd.data[15], 0x66);

  EXPECT_TRUE(records[4].frame.error);
  EXPECT_EQ(records[4].frame.id, 0x80U) << "the error class bits, without CAN_ERR_FLAG";
  EXPECT_EQ(records[5].frame.length, 0) << "a data frame may carry no bytes";
  EXPECT_EQ(records[6].frame.length, 8) << "a DLC suffix above 8 keeps the 8 data bytes";
  EXPECT_EQ(records[7].frame.length, 3) << "dots may separate bytes, as cansend writes them";
  EXPECT_EQ(records[7].interface, "vcan1");

  const std::vector<SkippedLine>& skipped = reader.skipped();
  ASSERT_EQ(skipped.size(), 4U) << "the blank line is neither a frame nor an error";
  EXPECT_EQ(skipped[0].line_number, 4U);
  EXPECT_NE(skipped[0].problem.find("timestamp 'this' is not"), std::string::npos) << skipped[0].problem;
  EXPECT_EQ(skipped[1].line_number, 9U);
  EXPECT_NE(skipped[1].problem.find("timestamp"), std::string::npos);
  EXPECT_EQ(skipped[2].line_number, 11U);
  EXPECT_NE(skipped[2].problem.find("exceeds 7FF"), std::string::npos);
  EXPECT_EQ(skipped[3].line_number, 12U);
  EXPECT_NE(skipped[3].problem.find("pairs of hex digits"), std::string::npos);
  EXPECT_EQ(reader.frames_read(), 8U);
}

TEST(CandumpLog, ImpossibleFramesAndTimesAreRefusedNamingTheProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"(1.0) can0 123##0112233445566778899AABBCCDDEE", "CAN FD frame of 14 bytes"},
      {"(1.0) can0 123##0" + std::string(2 * 9, 'A'), "CAN FD frame of 9 bytes"},
      {"(1.0) can0 20000004#000800", "error frame of 3 bytes (error frames carry 8)"},
      {"(1.0) can0 123#11223344 junk", "unexpected text after the frame"},
      {"(9223372036.0) can0 123#11", "timestamp '(9223372036.0)' is after 2262"},
      {"(99999999999999999999.0) can0 123#11", "timestamp '(99999999999999999999.0)' is after 2262"},
      {"(99999999999999999999.x) can0 123#11", "is not (seconds.fraction)"},
  };
  for (const auto& [line, expected] : cases) {
    std::string problem;
    EXPECT_FALSE(parse_candump_line(line, problem).has_value()) << line;
    EXPECT_NE(problem.find(expected), std::string::npos) << line << ": " << problem;
  }
  std::string problem;
  const std::optional<CandumpRecord> latest =
      parse_candump_line("(9223372035.999999) can0 123##0" + std::string(24, '5'), problem);
  ASSERT_TRUE(latest.has_value()) << problem;
  EXPECT_EQ(latest->frame.timestamp_ns, 9'223'372'035'999'999'000LL) << "the latest second that fits int64 nanoseconds";
  EXPECT_EQ(latest->frame.length, 12);
}

TEST(CandumpLog, CanonicalLinesFormatBackIdentically) {
  for (const std::string line : {"(1436509052.249713) vcan0 044#2A366C2BBA", "(1436509052.250000) can0 12345678#R",
                                 "(1436509052.250100) can0 7FF#R8", "(0.000001) can0 123##1AABB",
                                 "(1436509052.250300) can0 20000080#0000000000000000", "(12.500000) can1 123#"}) {
    std::string problem;
    const auto record = parse_candump_line(line, problem);
    ASSERT_TRUE(record.has_value()) << line << ": " << problem;
    EXPECT_EQ(format_candump_line(*record), line);
  }
}

TEST(CandumpLog, WrittenFramesReadBackIdentically) {
  const std::string path =
      std::filesystem::temp_directory_path() / ("lsre_candump_" + std::to_string(getpid()) + ".log");
  std::mt19937 random(3);
  std::vector<CandumpRecord> written;
  {
    CandumpLogWriter writer(path);
    for (int i = 0; i < 200; ++i) {
      CandumpRecord record;
      record.interface = "can0";
      record.frame.timestamp_ns = 1'700'000'000'000'000'000LL + i * 10'000'000LL + (random() % 1000) * 1000;
      record.frame.extended = random() % 2 == 0;
      record.frame.id = record.frame.extended ? random() & 0x1FFFFFFFU : random() & 0x7FFU;
      record.frame.fd = random() % 4 == 0;
      constexpr std::array<std::uint8_t, 16> kLengths = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
      record.frame.length = record.frame.fd ? kLengths[random() % kLengths.size()] : random() % 9;
      for (std::size_t b = 0; b < record.frame.length; ++b) record.frame.data[b] = static_cast<std::uint8_t>(random());
      writer.write(record);
      written.push_back(record);
    }
  }
  CandumpLogReader reader(path);
  const std::vector<CandumpRecord> read = read_all(reader);
  std::filesystem::remove(path);
  ASSERT_EQ(read.size(), written.size());
  EXPECT_TRUE(reader.skipped().empty());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].frame.id, written[i].frame.id);
    EXPECT_EQ(read[i].frame.extended, written[i].frame.extended);
    EXPECT_EQ(read[i].frame.fd, written[i].frame.fd);
    EXPECT_EQ(read[i].frame.timestamp_ns, written[i].frame.timestamp_ns);
    ASSERT_EQ(read[i].frame.length, written[i].frame.length);
    EXPECT_TRUE(std::equal(read[i].frame.data.begin(), read[i].frame.data.begin() + read[i].frame.length,
                           written[i].frame.data.begin()));
  }
}

TEST(CandumpLog, AMissingFileIsAClearError) {
  EXPECT_THROW(CandumpLogReader("/nonexistent/can.log"), std::runtime_error);
}

}  // namespace
}  // namespace lsre::hal

// labels.csv reading and writing (see labels_csv.hpp).
#include "lsre/dataset/labels_csv.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lsre::dataset {
namespace {

constexpr const char* kHeader = "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame";
constexpr double kLastFrame = 100'000'000;  // over 115 days at 10 fps: beyond any clip
constexpr double kLatestTime = 1e9;         // seconds; and "%.3f" of it fits a row
constexpr double kShortestFrameStep = 1e-3;  // seconds: clips run at most 1000 fps, and rows keep milliseconds

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream stream(line);
  while (std::getline(stream, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::optional<bool> parse_flag(const std::string& field, const char* column, const std::string& where) {
  if (field.empty()) return std::nullopt;
  if (field == "0") return false;
  if (field == "1") return true;
  throw std::runtime_error(where + ": " + column + " must be 0, 1 or empty, got \"" + field + "\"");
}

double parse_number(const std::string& field, const char* column, const std::string& where) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error != std::errc() || end != field.data() + field.size() || !std::isfinite(value)) {
    throw std::runtime_error(where + ": " + column + " is not a number: \"" + field + "\"");
  }
  return value;
}

FrameLabel parse_row(const std::vector<std::string>& fields, const std::string& where) {
  if (fields.size() != 6) {
    throw std::runtime_error(where + ": expected 6 fields, got " + std::to_string(fields.size()));
  }
  FrameLabel label;
  const double frame = parse_number(fields[0], "frame", where);
  if (frame < 0 || frame != std::floor(frame) || frame > kLastFrame) {
    throw std::runtime_error(where + ": frame must be a whole number in 0.." + std::to_string(kLastFrame));
  }
  label.frame = static_cast<int>(frame);
  label.t_s = parse_number(fields[1], "t_s", where);
  label.gt_unsafe = parse_flag(fields[2], "gt_unsafe", where);
  label.teacher_unsafe = parse_flag(fields[3], "teacher_unsafe", where);
  if (!fields[4].empty()) {
    const double confidence = parse_number(fields[4], "teacher_conf", where);
    if (confidence < 0.0 || confidence > 1.0) throw std::runtime_error(where + ": teacher_conf must be in [0, 1]");
    label.teacher_conf = static_cast<float>(confidence);
  }
  label.key_frame = parse_flag(fields[5], "key_frame", where).value_or(false);
  if (label.teacher_conf && !label.teacher_unsafe) {
    throw std::runtime_error(where + ": teacher_conf without teacher_unsafe");
  }
  return label;
}

}  // namespace

std::vector<FrameLabel> read_labels_csv(const std::string& path) {
  std::ifstream stream(path);
  if (!stream) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(stream, line) || line != kHeader) {
    throw std::runtime_error(path + ":1: expected the header \"" + std::string(kHeader) + "\"");
  }
  std::vector<FrameLabel> labels;
  for (int line_number = 2; std::getline(stream, line); ++line_number) {
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number);
    FrameLabel label = parse_row(split_fields(line), where);
    if (label.frame != static_cast<int>(labels.size())) {
      throw std::runtime_error(where + ": expected frame " + std::to_string(labels.size()) + ", got " +
                               std::to_string(label.frame));
    }
    if (label.t_s < 0.0 || label.t_s > kLatestTime ||
        (!labels.empty() && !(label.t_s >= labels.back().t_s + kShortestFrameStep - 1e-9))) {
      throw std::runtime_error(where + ": t_s " + std::to_string(label.t_s) +
                               " must be at least 1 ms after the frame before's (" +
                               (labels.empty() ? std::string("0 at the least") : std::to_string(labels.back().t_s)) +
                               ") and at most 1e9 s");
    }
    labels.push_back(label);
  }
  if (labels.empty()) throw std::runtime_error(path + ": no frames");
  return labels;
}

void write_labels_csv(const std::string& path, const std::vector<FrameLabel>& labels) {
  const std::string temporary = path + ".partial";
  {
    std::ofstream stream(temporary);
    if (!stream) throw std::runtime_error(temporary + ": cannot create");
    stream << kHeader << "\n";
    for (const FrameLabel& label : labels) {
      char line[96];
      const auto flag = [](const std::optional<bool>& value) { return value ? (*value ? "1" : "0") : ""; };
      char confidence[16] = "";
      if (label.teacher_conf) std::snprintf(confidence, sizeof(confidence), "%.3f", *label.teacher_conf);
      const int written =
          std::snprintf(line, sizeof(line), "%d,%.3f,%s,%s,%s,%s\n", label.frame, label.t_s, flag(label.gt_unsafe),
                        flag(label.teacher_unsafe), confidence, label.key_frame ? "1" : "0");
      if (written < 0 || static_cast<std::size_t>(written) >= sizeof(line)) {
        throw std::runtime_error(temporary + ": frame " + std::to_string(label.frame) + " does not fit a row");
      }
      stream << line;
    }
    stream.close();
    if (!stream) throw std::runtime_error(temporary + ": write failed");
  }
  std::filesystem::rename(temporary, path);
}

}  // namespace lsre::dataset

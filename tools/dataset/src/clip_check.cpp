// check_clip (see clip_check.hpp).
#include "lsre/dataset/clip_check.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "lsre/dataset/labels_csv.hpp"
#include "lsre/hal/ego_state.hpp"

namespace lsre::dataset {
namespace {

namespace fs = std::filesystem;

std::string check_view(const ClipMeta& meta, const std::string& view) {
  const fs::path folder = fs::path(meta.folder) / "cam" / view;
  if (!fs::is_directory(folder)) throw std::runtime_error(folder.string() + ": missing (meta.json names this camera)");
  std::size_t images = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    const std::string extension = entry.path().extension().string();
    if (extension == ".png" || extension == ".jpg") ++images;
  }
  if (images != static_cast<std::size_t>(meta.frames)) {
    throw std::runtime_error(folder.string() + ": " + std::to_string(images) + " images, but meta.json has " +
                             std::to_string(meta.frames) + " frames");
  }
  int width = 0, height = 0;
  for (int frame = 0; frame < meta.frames; ++frame) {
    const std::string path = view_image_path(meta.folder, view, frame);
    const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (image.empty()) throw std::runtime_error(path + ": missing or not an image");
    if (frame == 0) {
      width = image.cols;
      height = image.rows;
    } else if (image.cols != width || image.rows != height) {
      throw std::runtime_error(path + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                               ", but frame 0 of this camera is " + std::to_string(width) + "x" +
                               std::to_string(height));
    }
  }
  return std::to_string(width) + "x" + std::to_string(height);
}

/// The rows of a CSV file with a header line, split at commas; every row must
/// have the header's number of fields.
std::vector<std::vector<std::string>> csv_rows(const fs::path& path) {
  std::ifstream file(path);
  std::string line;
  if (!std::getline(file, line)) throw std::runtime_error(path.string() + ": empty (no header line)");
  const auto split = [](const std::string& text) {
    std::vector<std::string> fields(1);
    for (const char c : text) {
      if (c == ',') {
        fields.emplace_back();
      } else {
        fields.back() += c;
      }
    }
    return fields;
  };
  const std::vector<std::string> header = split(line);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(file, line)) {
    rows.push_back(split(line));
    if (rows.back().size() != header.size()) {
      throw std::runtime_error(path.string() + ":" + std::to_string(rows.size() + 1) + ": " +
                               std::to_string(rows.back().size()) + " fields, the header has " +
                               std::to_string(header.size()));
    }
  }
  return rows;
}

/// reports.csv's state column.
constexpr std::size_t kReportStateField = 4;

}  // namespace

ClipCheck check_clip(const std::string& folder, const std::string& dbc_path) {
  ClipCheck check;
  check.meta = load_clip_meta(folder);
  for (const std::string& view : check.meta.views) check.image_sizes.push_back(check_view(check.meta, view));
  const bool recording = check.meta.source == "lsred";
  const std::vector<EgoSample> ego =
      recording ? read_clip_ego_as_logged(check.meta, dbc_path) : read_clip_ego(check.meta, dbc_path);
  for (std::size_t frame = 0; frame < ego.size(); ++frame) {
    if (!ego[frame].valid()) check.frames_without_ego.push_back(static_cast<int>(frame));
  }
  const fs::path labels = fs::path(folder) / "labels.csv";
  if (fs::exists(labels)) {
    const std::vector<FrameLabel> rows = read_labels_csv(labels.string());
    if (rows.size() != static_cast<std::size_t>(check.meta.frames)) {
      throw std::runtime_error(labels.string() + ": " + std::to_string(rows.size()) + " rows, but meta.json has " +
                               std::to_string(check.meta.frames) + " frames");
    }
    check.has_labels = true;
    for (const FrameLabel& row : rows) check.labelled_frames += row.teacher_unsafe.has_value() ? 1 : 0;
  }
  const fs::path reports = fs::path(folder) / "reports.csv";
  std::vector<std::vector<std::string>> rows;
  if (fs::exists(reports)) {
    rows = csv_rows(reports);
    check.report_rows = rows.size();
    check.has_reports = true;
    if (check.report_rows != static_cast<std::size_t>(check.meta.frames)) {
      throw std::runtime_error(reports.string() + ": " + std::to_string(check.report_rows) +
                               " rows, but meta.json has " + std::to_string(check.meta.frames) + " frames");
    }
  }
  // Where a recording lacks the ego state, lsred must have said FAULT.
  for (const int frame : check.frames_without_ego) {
    const bool fault = !rows.empty() && rows[static_cast<std::size_t>(frame)][kReportStateField] == "FAULT";
    if (!fault) {
      throw std::runtime_error((fs::path(folder) / "can.log").string() + ": frame " + std::to_string(frame) +
                               ": no valid " +
                               std::string(hal::ego_quantity_name(static_cast<hal::EgoQuantity>(
                                   ego[static_cast<std::size_t>(frame)].invalid_quantity))) +
                               " logged in the 200 ms before it, and reports.csv does not say FAULT there");
    }
  }
  return check;
}

}  // namespace lsre::dataset

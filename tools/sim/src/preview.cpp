// write_preview (see preview.hpp).
#include "lsre/sim/preview.hpp"

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace lsre::sim {
namespace {

constexpr const char* kViews[] = {"front", "left", "right", "rear"};
constexpr int kTile = 192;
constexpr int kCaption = 22;

std::vector<int> ground_truth(const std::string& clip) {
  std::ifstream labels(clip + "/labels.csv");
  if (!labels) throw std::runtime_error(clip + "/labels.csv: cannot open");
  std::vector<int> unsafe;
  std::string line;
  std::getline(labels, line);  // header
  while (std::getline(labels, line)) {
    int frame = 0, label = 0;
    double time = 0.0;
    if (std::sscanf(line.c_str(), "%d,%lf,%d", &frame, &time, &label) == 3) unsafe.push_back(label);
  }
  return unsafe;
}

}  // namespace

void write_preview(const std::string& clip, const std::vector<int>& frames, const std::string& path) {
  const std::vector<int> unsafe = ground_truth(clip);
  cv::Mat sheet(static_cast<int>(frames.size()) * (kTile + kCaption), 4 * kTile, CV_8UC3, cv::Scalar(30, 30, 30));
  for (std::size_t row = 0; row < frames.size(); ++row) {
    const int frame = frames[row];
    const int top = static_cast<int>(row) * (kTile + kCaption);
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", frame);
    for (int view = 0; view < 4; ++view) {
      const std::string file = clip + "/cam/" + kViews[view] + "/" + name;
      const cv::Mat image = cv::imread(file, cv::IMREAD_COLOR);
      if (image.empty()) throw std::runtime_error(file + ": cannot read the image");
      cv::Mat tile;
      cv::resize(image, tile, cv::Size(kTile, kTile), 0.0, 0.0, cv::INTER_NEAREST);
      tile.copyTo(sheet(cv::Rect(view * kTile, top + kCaption, kTile, kTile)));
      cv::putText(sheet, kViews[view], cv::Point(view * kTile + 4, top + kCaption + 14), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    const bool is_unsafe = frame < static_cast<int>(unsafe.size()) && unsafe[static_cast<std::size_t>(frame)] != 0;
    char caption[96];
    std::snprintf(caption, sizeof(caption), "frame %d  t %.1f s  gt: %s", frame, frame / 10.0,
                  is_unsafe ? "UNSAFE" : "safe");
    cv::putText(sheet, caption, cv::Point(6, top + 16), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                is_unsafe ? cv::Scalar(60, 60, 255) : cv::Scalar(140, 230, 140), 1, cv::LINE_AA);
  }
  if (!cv::imwrite(path, sheet, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw std::runtime_error(path + ": cannot write the preview");
  }
}

}  // namespace lsre::sim

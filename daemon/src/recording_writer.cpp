// write_recording (see recording_writer.hpp).
#include "lsre/daemon/recording_writer.hpp"

#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "lsre/hal/candump_log.hpp"

namespace lsre::daemon {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": cannot write (disk full?)");
}

nlohmann::json meta_json(const RecordingContents& contents, const RecorderSettings& settings) {
  const double fps = 1e9 / static_cast<double>(settings.tick_period_ns);
  nlohmann::json meta;
  meta["source"] = "lsred";
  meta["category"] = "unknown";
  meta["fps"] = fps;
  meta["frames"] = contents.ticks.size();
  meta["duration_s"] = static_cast<double>(contents.ticks.size()) / fps;
  meta["can_log_start_ns"] = contents.ticks.front().sensor_ns;
  meta["cameras"] = nlohmann::json::array();
  for (const RecorderView& view : settings.views) {
    nlohmann::json camera = {{"name", view.name}, {"width", view.width}, {"height", view.height}};
    if (view.horizontal_fov_deg > 0.0) camera["horizontal_fov_deg"] = view.horizontal_fov_deg;  // 0: not known
    meta["cameras"].push_back(std::move(camera));
  }
  nlohmann::json triggers = nlohmann::json::array();
  for (const RecordingTriggerEvent& event : contents.triggers) {
    nlohmann::json entry = {{"tick", event.tick}, {"triggers", recording_trigger_names(event.triggers)}};
    if (!event.reason.empty()) entry["reason"] = event.reason;
    triggers.push_back(std::move(entry));
  }
  meta["recording"] = {{"ground_truth", false},
                       {"model", settings.model_id},
                       {"first_tick", contents.ticks.front().report.tick},
                       {"last_tick", contents.ticks.back().report.tick},
                       {"first_stamp_ns", contents.ticks.front().report.stamp_ns},
                       {"triggers", std::move(triggers)}};
  return meta;
}

std::string reports_csv(const RecordingContents& contents) {
  std::string csv =
      "frame,tick,sensor_ns,stamp_ns,state,early_warning,margin,value,risk,faults,rollout_steps,latency_us\n";
  char line[320];
  for (std::size_t frame = 0; frame < contents.ticks.size(); ++frame) {
    const RecorderTick& tick = contents.ticks[frame];
    const TickReport& report = tick.report;
    std::snprintf(line, sizeof line, "%zu,%" PRIu64 ",%" PRId64 ",%" PRId64 ",%s,%d,%.9g,%.9g,%.9g,%" PRIu32 ",%u,%u\n",
                  frame, report.tick, tick.sensor_ns, report.stamp_ns, risk_state_name(report.state),
                  report.early_warning ? 1 : 0, static_cast<double>(report.margin), static_cast<double>(report.value),
                  static_cast<double>(report.risk), report.faults, static_cast<unsigned>(report.rollout_steps),
                  static_cast<unsigned>(report.latency_us));
    csv += line;
  }
  return csv;
}

void write_images(const RecordingContents& contents, const RecorderSettings& settings, const fs::path& folder) {
  std::size_t offset = 0;
  cv::Mat bgr;
  for (std::size_t frame = 0; frame < contents.ticks.size(); ++frame) {
    for (const RecorderView& view : settings.views) {
      // The pixels are only read: OpenCV's header over them does not copy.
      const cv::Mat rgb(view.height, view.width, CV_8UC3, const_cast<std::uint8_t*>(contents.pixels.data() + offset));
      offset += static_cast<std::size_t>(view.width) * static_cast<std::size_t>(view.height) * 3;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.png", frame);
      const fs::path path = folder / "cam" / view.name / name;
      bool written = false;
      try {
        written = cv::imwrite(path.string(), bgr);
      } catch (const cv::Exception&) {
        written = false;
      }
      if (!written) throw std::runtime_error(path.string() + ": cannot write the image (disk full?)");
    }
  }
}

}  // namespace

void write_recording(const RecordingContents& contents, const RecorderSettings& settings, const fs::path& folder) {
  if (contents.ticks.empty()) throw std::runtime_error(folder.string() + ": a recording needs at least one frame");
  try {
    fs::create_directories(folder);
    for (const RecorderView& view : settings.views) fs::create_directories(folder / "cam" / view.name);
  } catch (const fs::filesystem_error& failure) {
    throw std::runtime_error(folder.string() + ": cannot create the recording's folders: " + failure.what());
  }
  write_images(contents, settings, folder);
  {
    hal::CandumpLogWriter can((folder / "can.log").string());
    for (const hal::CanFrame& frame : contents.can_frames) can.write({frame, settings.can_interface});
    can.flush();
  }
  write_text(folder / "reports.csv", reports_csv(contents));
  // meta.json last: a clip reader that finds it finds everything else.
  write_text(folder / "meta.json", meta_json(contents, settings).dump(2) + "\n");
}

}  // namespace lsre::daemon

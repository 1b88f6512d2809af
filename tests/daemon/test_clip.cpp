// Test fixtures for the daemon (see test_clip.hpp).
#include "test_clip.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "lsre/hal/candump_log.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/models/model_file.hpp"

namespace lsre::test {
namespace {

constexpr std::int64_t kClipStartNs = 1'700'000'000'000'000'000LL;
constexpr const char* kViews[] = {"front", "left", "right", "rear"};

/// A moving diagonal pattern, different per view and frame, never black, saturated or frozen.
cv::Mat test_image(int side, int view, int frame) {
  cv::Mat image(side, side, CV_8UC3);
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const int wave = (x + y + 3 * frame + 17 * view) % 64;
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<std::uint8_t>(60 + 2 * wave), static_cast<std::uint8_t>(90 + view * 20),
                    static_cast<std::uint8_t>(50 + (frame * 7 + x) % 120));
    }
  }
  return image;
}

/// `values` encoded as the DBC says; with `beyond_range`, as if its ranges were not there
/// (a sender that breaks the DBC).
hal::CandumpRecord ego_frame(const hal::DbcDatabase& database, const std::string& message_name,
                             const std::vector<std::pair<std::string, double>>& values, std::int64_t time_ns,
                             bool beyond_range = false) {
  const hal::DbcMessage& message = *database.message(message_name);
  hal::CandumpRecord record;
  record.interface = "can0";
  record.frame.id = message.id;
  record.frame.length = static_cast<std::uint8_t>(message.length);
  record.frame.timestamp_ns = time_ns;
  for (const auto& [name, value] : values) {
    hal::DbcSignal signal = *message.signal(name);
    if (beyond_range) signal.minimum = signal.maximum = 0.0;  // 0 and 0: unbounded
    EXPECT_TRUE(hal::encode(signal, value, std::span(record.frame.data.data(), message.length)));
  }
  return record;
}

}  // namespace

void write_test_clip(const std::string& folder, const TestClipOptions& options) {
  for (int view = 0; view < 4; ++view) {
    const std::filesystem::path camera = std::filesystem::path(folder) / "cam" / kViews[view];
    std::filesystem::create_directories(camera);
    const int frames = view == 0 && options.front_frames >= 0 ? options.front_frames : options.frames;
    for (int frame = 0; frame < frames; ++frame) {
      const int content = view == 0 && options.frozen_from >= 0 ? std::min(frame, options.frozen_from) : frame;
      char name[16];
      std::snprintf(name, sizeof(name), "%06d.png", frame);
      cv::Mat image = test_image(options.side, view, content);
      if (view == 0 && options.black_from >= 0 && frame >= options.black_from) image.setTo(cv::Scalar(0, 0, 0));
      if (view == 0 && frame == options.small_front_frame) {
        image = test_image(options.side / 2, view, content);
      }
      cv::imwrite((camera / name).string(), image);
    }
  }
  const hal::DbcDatabase database = hal::load_dbc(LSRE_CONFIG_DIR "/ego.dbc");
  hal::CandumpLogWriter log((std::filesystem::path(folder) / "can.log").string());
  const double seconds = options.can_seconds >= 0 ? options.can_seconds : options.frames / options.fps;
  for (int step = 0; step * 0.02 <= seconds; ++step) {
    const double t = step * 0.02;
    if (t >= options.can_gap_from && t < options.can_gap_to) continue;  // the bus falls silent
    const std::int64_t time = kClipStartNs + static_cast<std::int64_t>(step) * 20'000'000;
    const bool out_of_range = options.speed_out_of_range_from >= 0.0 && t >= options.speed_out_of_range_from;
    log.write(ego_frame(database, "EgoMotion",
                        {{"Speed", out_of_range ? 150.0 : 12.0 + 2.0 * std::sin(t)},
                         {"LongitudinalAcceleration", 0.5 * std::cos(t)},
                         {"YawRate", 0.05 * std::sin(2 * t)}},
                        time, out_of_range));
    log.write(ego_frame(database, "EgoSteering", {{"SteeringAngle", 0.02 * std::sin(t)}}, time));
    log.write(ego_frame(database, "EgoCommand", {{"AccelerationCommand", -0.2}, {"SteeringCommand", 0.01}}, time));
  }
  log.flush();
  std::ofstream(std::filesystem::path(folder) / "meta.json")
      << "{\"source\": \"test\", \"category\": \"normal\", \"fps\": " << options.fps << "}\n";
}

void write_test_model(const std::string& path) {
  models::ModelMetadata metadata = models::ModelMetadata::with_identity_normalisation(models::ModelArchitecture{});
  models::save_model(path, models::random_model(metadata, 42));
}

void write_test_config(const std::string& path, const std::string& clip, const std::string& model,
                       const std::string& extra, std::uint32_t dds_domain) {
  std::ofstream config(path);
  config << "[model]\npath = \"" << model << "\"\nengine = \"cpu\"\n";
  for (const char* view : kViews) {
    config << "[cameras." << view << "]\nsource = \"replay:" << clip << "/cam/" << view
           << "\"\nwidth = 64\nheight = 64\nfps = 10.0\n";
  }
  config << "[can]\ninterface = \"replay:" << clip << "/can.log\"\ndbc = \"" << LSRE_CONFIG_DIR "/ego.dbc\"\n";
  config << "[realtime]\nlock_memory = false\ntick_priority = 0\nheap_reserve_mb = 0\n";
  config << "[dds]\ndomain = " << dds_domain << "\ncyclonedds_config = \"file://" << LSRE_CONFIG_DIR
         << "/cyclonedds.xml\"\n";
  config << "[watchdog]\nsystemd = false\n";
  config << extra;
}

std::string fresh_test_folder(const std::string& name) {
  const std::string folder = testing::TempDir() + "/lsre_" + std::to_string(getpid()) + "_" + name;
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

std::uint32_t test_dds_domain(std::uint32_t first, std::uint32_t count) {
  const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::size_t mix = std::hash<std::string>{}(name) ^ (static_cast<std::size_t>(getpid()) * 2654435761U);
  return first + static_cast<std::uint32_t>(mix % count);
}

}  // namespace lsre::test

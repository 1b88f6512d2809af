// write_clip (see clip_writer.hpp).
#include "lsre/sim/clip_writer.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "frame_clock.hpp"
#include "lsre/hal/candump_log.hpp"
#include "lsre/sim/dynamics.hpp"
#include "lsre/sim/renderer.hpp"
#include "lsre/sim/rules.hpp"

namespace lsre::sim {
namespace {

constexpr std::int64_t kClipEpochNs = 1'700'000'000'000'000'000LL;  // the log's clock at t = 0

/// Frames of the clip, and what each step of the world does.
template <typename OnFrame, typename OnCanStep>
void run_world(World& world, const ClipSpec& spec, double fps, OnFrame&& on_frame, OnCanStep&& on_can_step) {
  const int frames = static_cast<int>(std::lround(spec.duration_s * fps));
  const FrameClock clock = frame_clock(fps);
  for (int frame = 0; frame < frames; ++frame) {
    on_frame(frame);
    for (int step_index = 0; step_index < clock.steps_per_frame; ++step_index) {
      on_can_step();
      step(world, clock.dt);
    }
  }
}

std::vector<HazardEvent> events_from(const std::vector<bool>& unsafe, const std::vector<std::string>& rules,
                                     double fps) {
  std::vector<HazardEvent> events;
  for (std::size_t frame = 0; frame < unsafe.size(); ++frame) {
    if (!unsafe[frame] || (frame > 0 && unsafe[frame - 1])) continue;
    std::size_t last = frame;
    while (last + 1 < unsafe.size() && unsafe[last + 1]) ++last;
    events.push_back({static_cast<double>(frame) / fps, static_cast<double>(last + 1) / fps, rules[frame]});
  }
  return events;
}

hal::CandumpRecord encode_frame(const hal::DbcMessage& message,
                                const std::vector<std::pair<const char*, double>>& values, std::int64_t time_ns) {
  hal::CandumpRecord record;
  record.interface = "can0";
  record.frame.id = message.id;
  record.frame.extended = message.extended;
  record.frame.length = static_cast<std::uint8_t>(message.length);
  record.frame.timestamp_ns = time_ns;
  for (const auto& [name, value] : values) {
    const hal::DbcSignal* signal = message.signal(name);
    if (signal == nullptr) throw std::runtime_error("ego.dbc: message " + message.name + " has no signal " + name);
    // Clamped to the signal's range: the simulator's ego stays within it, but a
    // command at its limit must not be refused by the encoder.
    const double clamped = std::clamp(value, signal->minimum, signal->maximum);
    hal::encode(*signal, clamped, std::span<std::uint8_t>(record.frame.data.data(), message.length));
  }
  return record;
}

nlohmann::json camera_json(const CameraMount& mount, const Renderer& renderer, int width, int height) {
  const double focal = renderer.focal_length(mount);
  return {{"name", mount.name},
          {"width", width},
          {"height", height},
          {"horizontal_fov_deg", mount.horizontal_fov_deg},
          {"fx", focal},
          {"fy", focal},
          // Drawn at twice the size and shrunk: the optical axis is a quarter pixel before the centre.
          {"cx", 0.5 * width - 0.25},
          {"cy", 0.5 * height - 0.25},
          {"model", "pinhole; the rear camera looks backwards, not mirrored"},
          {"mount",
           {{"forward_m", mount.forward},
            {"left_m", mount.left},
            {"up_m", mount.up},
            {"yaw_deg", mount.yaw * 180.0 / 3.14159265358979323846}}}};
}

std::string time_of_day_name(TimeOfDay time_of_day) {
  return time_of_day == TimeOfDay::day ? "day" : time_of_day == TimeOfDay::dusk ? "dusk" : "night";
}

}  // namespace

ClipLabels simulate_labels(const ClipSpec& spec, double fps) {
  World world = build_world(spec);
  ClipLabels labels;
  run_world(
      world, spec, fps,
      [&](int) {
        const Judgement judgement = judge(world);
        labels.unsafe.push_back(judgement.unsafe);
        labels.rules.push_back(judgement.rule);
        labels.cues.push_back(perception_cues(world));
      },
      [] {});
  labels.events = events_from(labels.unsafe, labels.rules, fps);
  return labels;
}

namespace {

/// The ego state as the vehicle's bus carries it: the three messages of
/// config/ego.dbc at every simulation step, into the clip's can.log.
class EgoCanLog {
 public:
  EgoCanLog(const std::string& dbc_path, const std::string& log_path)
      : database_(hal::load_dbc(dbc_path)),
        motion_(database_.message("EgoMotion")),
        steering_(database_.message("EgoSteering")),
        command_(database_.message("EgoCommand")),
        log_(log_path) {
    if (motion_ == nullptr || steering_ == nullptr || command_ == nullptr) {
      throw std::runtime_error(dbc_path + ": needs EgoMotion, EgoSteering and EgoCommand (config/ego.dbc)");
    }
  }

  /// The next step's three frames, 20 ms after the last.
  void write(const Ego& ego) {
    const std::int64_t time = kClipEpochNs + static_cast<std::int64_t>(step_++) * 20'000'000;
    log_.write(encode_frame(*motion_,
                            {{"Speed", ego.speed},
                             {"LongitudinalAcceleration", ego.acceleration},
                             {"YawRate", ego.yaw_rate},
                             {"MotionCounter", static_cast<double>(motion_counter_++ % 16)}},
                            time));
    log_.write(encode_frame(*steering_, {{"SteeringAngle", ego.steering}}, time));
    log_.write(encode_frame(
        *command_, {{"AccelerationCommand", ego.acceleration_command}, {"SteeringCommand", ego.steering_command}},
        time));
  }
  void flush() { log_.flush(); }

 private:
  hal::DbcDatabase database_;
  const hal::DbcMessage* motion_;
  const hal::DbcMessage* steering_;
  const hal::DbcMessage* command_;
  hal::CandumpLogWriter log_;
  int step_ = 0;
  int motion_counter_ = 0;
};

/// The views of one frame, as cam/<view>/<frame:06d>.png.
void write_views(const World& world, const ClipSpec& spec, int frame, const std::vector<CameraMount>& mounts,
                 const Renderer& renderer, const std::filesystem::path& clip, cv::Mat& image) {
  char name[16];
  std::snprintf(name, sizeof(name), "%06d.png", frame);
  for (std::size_t view = 0; view < mounts.size(); ++view) {
    const std::uint64_t noise_seed = (spec.seed * 1'000'003ULL + static_cast<std::uint64_t>(frame) * 4 + view) * 16 +
                                     static_cast<std::uint64_t>(spec.scenario) * 2 +
                                     static_cast<std::uint64_t>(spec.variant);
    renderer.render(world, mounts[view], noise_seed, image);
    const std::filesystem::path path = clip / "cam" / mounts[view].name / name;
    if (!cv::imwrite(path.string(), image)) throw std::runtime_error(path.string() + ": cannot write the image");
  }
}

/// labels.csv with the ground truth only (lsre label fills the teacher's
/// columns); the number of unsafe frames.
int write_ground_truth_labels(const std::vector<bool>& unsafe, double fps, const std::filesystem::path& path) {
  std::ofstream labels(path);
  labels << "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame\n";
  int unsafe_frames = 0;
  for (std::size_t frame = 0; frame < unsafe.size(); ++frame) {
    char line[64];
    std::snprintf(line, sizeof(line), "%zu,%.1f,%d,,,\n", frame, static_cast<double>(frame) / fps,
                  unsafe[frame] ? 1 : 0);
    labels << line;
    unsafe_frames += unsafe[frame] ? 1 : 0;
  }
  labels.close();
  if (!labels) throw std::runtime_error(path.string() + ": write failed");
  return unsafe_frames;
}

nlohmann::json clip_meta(const ClipSpec& spec, const ClipOptions& options, const std::vector<CameraMount>& mounts,
                         const Renderer& renderer, const ClipSummary& summary) {
  nlohmann::json meta;
  meta["source"] = "lsre sim";
  meta["category"] = std::string(scenario_name(spec.scenario));
  meta["variant"] = std::string(variant_name(spec.variant));
  meta["seed"] = spec.seed;
  meta["ego_driving"] = std::string(ego_driving_name(spec.ego_driving));
  meta["fps"] = options.fps;
  meta["frames"] = summary.frames;
  meta["duration_s"] = spec.duration_s;
  meta["can_log_start_ns"] = kClipEpochNs;
  meta["cameras"] = nlohmann::json::array();
  for (const CameraMount& mount : mounts) {
    meta["cameras"].push_back(camera_json(mount, renderer, options.width, options.height));
  }
  const World start = build_world(spec);
  meta["lighting"] = {{"time_of_day", time_of_day_name(start.lighting.time_of_day)},
                      {"fog", start.lighting.fog},
                      {"rain", start.lighting.rain}};
  meta["road"] = {{"lanes_forward", start.road.lanes_forward()},
                  {"lanes_backward", start.road.lanes_backward()},
                  {"lane_width_m", start.road.lane_width()}};
  meta["events"] = nlohmann::json::array();
  for (const HazardEvent& event : summary.events) {
    meta["events"].push_back({{"onset_s", event.onset_s}, {"end_s", event.end_s}, {"rule", event.rule}});
  }
  return meta;
}

void write_json(const nlohmann::json& json, const std::filesystem::path& path) {
  std::ofstream file(path);
  file << json.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace

ClipSummary write_clip(const ClipSpec& spec, const ClipOptions& options, const std::string& folder) {
  namespace fs = std::filesystem;
  const fs::path final_path(folder);
  const fs::path partial = final_path.parent_path() / ("." + final_path.filename().string() + ".partial");
  fs::remove_all(partial);
  // Whatever goes wrong, no half-written clip stays behind.
  struct RemoveUnlessDone {
    fs::path path;
    bool done = false;
    ~RemoveUnlessDone() {
      std::error_code ignored;
      if (!done) fs::remove_all(path, ignored);
    }
  } cleanup{partial};
  const std::vector<CameraMount> mounts = camera_mounts(options.horizontal_fov_deg);
  for (const CameraMount& mount : mounts) fs::create_directories(partial / "cam" / mount.name);
  EgoCanLog can(options.dbc_path, (partial / "can.log").string());

  World world = build_world(spec);
  const Renderer renderer(options.width, options.height);
  std::vector<bool> unsafe;
  std::vector<std::string> rules;
  cv::Mat image;
  run_world(
      world, spec, options.fps,
      [&](int frame) {
        const Judgement judgement = judge(world);
        unsafe.push_back(judgement.unsafe);
        rules.push_back(judgement.rule);
        write_views(world, spec, frame, mounts, renderer, partial, image);
      },
      [&] { can.write(world.ego); });
  can.flush();

  ClipSummary summary;
  summary.frames = static_cast<int>(unsafe.size());
  summary.events = events_from(unsafe, rules, options.fps);
  summary.unsafe_frames = write_ground_truth_labels(unsafe, options.fps, partial / "labels.csv");
  write_json(clip_meta(spec, options, mounts, renderer, summary), partial / "meta.json");
  fs::remove_all(final_path);  // a clip of the same name is replaced (--force)
  fs::rename(partial, final_path);
  cleanup.done = true;
  summary.folder = final_path.string();
  return summary;
}

}  // namespace lsre::sim

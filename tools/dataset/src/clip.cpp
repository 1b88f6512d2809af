// ClipMeta, image paths and ego samples (see clip.hpp).
#include "lsre/dataset/clip.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "lsre/dataset/json_file.hpp"
#include "lsre/hal/candump_log.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/ego_state.hpp"

namespace lsre::dataset {
namespace {

namespace fs = std::filesystem;

template <typename T>
T required(const nlohmann::json& object, const char* key, const std::string& file) {
  const auto item = object.find(key);
  if (item == object.end()) throw std::runtime_error(file + ": missing key \"" + key + "\"");
  try {
    return item->get<T>();
  } catch (const nlohmann::json::exception&) {
    throw std::runtime_error(file + ": key \"" + key + "\" has the wrong type (" + item->type_name() + ")");
  }
}

/// Whether a JSON integer fits T. JSON's non-negative integers parse as
/// unsigned, its negative ones as signed.
template <typename T>
bool fits_in(const nlohmann::json& item) {
  constexpr auto largest = static_cast<std::uint64_t>(std::numeric_limits<T>::max());
  if (item.is_number_unsigned()) return item.get<std::uint64_t>() <= largest;
  const auto value = item.get<std::int64_t>();
  if (value >= 0) return static_cast<std::uint64_t>(value) <= largest;
  return std::numeric_limits<T>::is_signed && value >= static_cast<std::int64_t>(std::numeric_limits<T>::min());
}

/// An integer key: a JSON float (40.7 frames) is refused, not truncated, and
/// one outside T's range (a negative seed, 2^32 frames) is refused, not wrapped.
template <typename T>
T required_integer(const nlohmann::json& object, const char* key, const std::string& file) {
  const auto item = object.find(key);
  if (item == object.end()) throw std::runtime_error(file + ": missing key \"" + key + "\"");
  if (!item->is_number_integer()) {
    throw std::runtime_error(file + ": key \"" + key + "\" must be a whole number (" + item->dump() + ")");
  }
  if (!fits_in<T>(*item)) {
    throw std::runtime_error(file + ": key \"" + key + "\" is out of range (" + item->dump() + ")");
  }
  return item->get<T>();
}

/// A camera's name is a folder under cam/: one plain, unique name.
void check_view_names(const std::vector<std::string>& views, const std::string& file) {
  for (std::size_t i = 0; i < views.size(); ++i) {
    const std::string& view = views[i];
    const std::string where = file + ": cameras[" + std::to_string(i) + "].name";
    if (view.empty() || view == "." || view == ".." || view.find_first_of("/\\") != std::string::npos ||
        view.find('\0') != std::string::npos) {
      throw std::runtime_error(where + " \"" + view + "\" is not a folder name (cam/<name>/)");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (views[j] == view) throw std::runtime_error(where + " \"" + view + "\" is given twice");
    }
  }
}

std::vector<ClipEvent> events_of(const nlohmann::json& meta, const std::string& file, double duration_s) {
  std::vector<ClipEvent> events;
  if (!meta.contains("events")) return events;
  for (const nlohmann::json& event : required<nlohmann::json::array_t>(meta, "events", file)) {
    const std::string where = file + ": events[" + std::to_string(events.size()) + "]";
    ClipEvent parsed{required<double>(event, "onset_s", where), required<double>(event, "end_s", where),
                     required<std::string>(event, "rule", where)};
    if (!(parsed.end_s > parsed.onset_s)) throw std::runtime_error(where + ": end_s must be after onset_s");
    if (parsed.onset_s < 0.0 || parsed.end_s > duration_s + 1e-6) {
      throw std::runtime_error(where + ": the event must lie within the clip's 0.." + std::to_string(duration_s) +
                               " s");
    }
    events.push_back(std::move(parsed));
  }
  return events;
}

}  // namespace

ClipMeta load_clip_meta(const std::string& folder) {
  const std::string file = (fs::path(folder) / "meta.json").string();
  const nlohmann::json meta = read_json_file(file, "(every clip has a meta.json)");
  ClipMeta clip;
  clip.folder = folder;
  clip.source = required<std::string>(meta, "source", file);
  clip.category = required<std::string>(meta, "category", file);
  clip.fps = required<double>(meta, "fps", file);
  clip.frames = required_integer<int>(meta, "frames", file);
  clip.can_log_start_ns = required_integer<std::int64_t>(meta, "can_log_start_ns", file);
  if (!(clip.fps > 0.0 && clip.fps <= 1000.0)) throw std::runtime_error(file + ": fps must be in (0, 1000]");
  if (clip.frames <= 0) throw std::runtime_error(file + ": frames must be positive");
  clip.duration_s = meta.contains("duration_s") ? required<double>(meta, "duration_s", file) : clip.frames / clip.fps;
  if (std::abs(clip.duration_s * clip.fps - clip.frames) > 0.5) {
    throw std::runtime_error(file + ": duration_s and frames / fps disagree");
  }
  // A simulated clip is re-simulated from its seed (the emulated teacher): no default.
  const bool simulated = clip.source == "lsre sim";
  clip.variant = simulated || meta.contains("variant") ? required<std::string>(meta, "variant", file) : "indist";
  clip.seed = simulated || meta.contains("seed") ? required_integer<std::uint64_t>(meta, "seed", file) : 0;
  // Clips made before the simulator could vary its ego drove as scripted.
  clip.ego_driving = meta.contains("ego_driving") ? required<std::string>(meta, "ego_driving", file) : "scripted";
  for (const nlohmann::json& camera : required<nlohmann::json::array_t>(meta, "cameras", file)) {
    clip.views.push_back(required<std::string>(camera, "name", file + ": cameras[]"));
    clip.horizontal_fov_deg.push_back(camera.contains("horizontal_fov_deg")
                                          ? required<double>(camera, "horizontal_fov_deg", file + ": cameras[]")
                                          : 0.0);
  }
  check_view_names(clip.views, file);
  clip.events = events_of(meta, file, clip.duration_s);
  return clip;
}

std::string view_image_path(const std::string& folder, const std::string& view, int frame) {
  char name[16];
  std::snprintf(name, sizeof(name), "%06d", frame);
  const fs::path base = fs::path(folder) / "cam" / view / name;
  const fs::path png = fs::path(base.string() + ".png");
  if (fs::exists(png)) return png.string();
  const fs::path jpg = fs::path(base.string() + ".jpg");
  return fs::exists(jpg) ? jpg.string() : png.string();
}

std::vector<EgoSample> read_clip_ego_as_logged(const ClipMeta& meta, const std::string& dbc_path) {
  const std::string log = (fs::path(meta.folder) / "can.log").string();
  hal::EgoStateDecoder decoder(hal::load_dbc(dbc_path), hal::default_ego_mapping());
  hal::CandumpLogReader reader(log);
  std::vector<EgoSample> samples;
  samples.reserve(static_cast<std::size_t>(meta.frames));
  hal::CandumpRecord record;
  bool pending = reader.next(record);
  for (int frame = 0; frame < meta.frames; ++frame) {
    const auto time = meta.can_log_start_ns + static_cast<std::int64_t>(std::llround(frame * 1e9 / meta.fps));
    for (; pending && record.frame.timestamp_ns <= time; pending = reader.next(record)) {
      decoder.on_frame(record.frame);
    }
    const hal::EgoState state = decoder.state().load();
    EgoSample sample;
    // As the daemon judges it: a quantity not logged within the timeout is stale, not held.
    const hal::EgoCheck check = hal::check_ego_state(state, time, kEgoTimeoutNs);
    for (std::size_t quantity = 0; quantity < hal::kEgoQuantityCount && sample.valid(); ++quantity) {
      if (((check.stale | check.out_of_range) >> quantity & 1U) != 0)
        sample.invalid_quantity = static_cast<int>(quantity);
    }
    for (std::size_t i = 0; i < 4; ++i) sample.ego[i] = static_cast<float>(state.values[i]);
    sample.action[0] =
        static_cast<float>(state.values[static_cast<std::size_t>(hal::EgoQuantity::acceleration_command)]);
    sample.action[1] = static_cast<float>(state.values[static_cast<std::size_t>(hal::EgoQuantity::steering_command)]);
    samples.push_back(sample);
  }
  if (!reader.skipped().empty()) {
    const hal::SkippedLine& first = reader.skipped().front();
    throw std::runtime_error(log + ":" + std::to_string(first.line_number) + ": " + first.problem);
  }
  return samples;
}

std::vector<EgoSample> read_clip_ego(const ClipMeta& meta, const std::string& dbc_path) {
  std::vector<EgoSample> samples = read_clip_ego_as_logged(meta, dbc_path);
  for (std::size_t frame = 0; frame < samples.size(); ++frame) {
    if (samples[frame].valid()) continue;
    throw std::runtime_error(
        (fs::path(meta.folder) / "can.log").string() + ": frame " + std::to_string(frame) + ": no valid " +
        std::string(hal::ego_quantity_name(static_cast<hal::EgoQuantity>(samples[frame].invalid_quantity))) +
        " logged in the 200 ms before it");
  }
  return samples;
}

}  // namespace lsre::dataset

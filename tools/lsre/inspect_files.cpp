// `lsre inspect` for the project's text formats (see inspect_files.hpp).
#include "inspect_files.hpp"

#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "lsre/config/toml_config_file.hpp"
#include "lsre/daemon/daemon_config.hpp"
#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"
#include "lsre/dataset/splits.hpp"
#include "lsre/hal/candump_log.hpp"
#include "lsre/label/vlm_config.hpp"

namespace lsre::tools {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kSkippedLinesShown = 10;

std::string folder_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

/// Whether the config's text (read within the config size limit, so that a
/// huge file is refused before it is read) has a [vlm] table.
bool has_vlm_section(const std::string& path) {
  const std::string text = config::read_config_file(path);
  return text.rfind("[vlm]", 0) == 0 || text.find("\n[vlm]") != std::string::npos;
}

int inspect_meta(const std::string& path) {
  const dataset::ClipMeta meta = dataset::load_clip_meta(folder_of(path));
  std::printf("%s: a clip's meta.json (%s, %s/%s)\n", path.c_str(), meta.source.c_str(), meta.category.c_str(),
              meta.variant.c_str());
  std::printf("  frames   %d at %.3g fps (%.1f s)\n", meta.frames, meta.fps, meta.duration_s);
  std::printf("  cameras  %zu:", meta.views.size());
  for (const std::string& view : meta.views) std::printf(" %s", view.c_str());
  std::printf("\n  events   %zu\n", meta.events.size());
  return 0;
}

int inspect_labels(const std::string& path) {
  const std::vector<dataset::FrameLabel> labels = dataset::read_labels_csv(path);
  std::size_t key_frames = 0, judged = 0, teacher_unsafe = 0, truth = 0, truth_unsafe = 0;
  for (const dataset::FrameLabel& label : labels) {
    key_frames += label.key_frame ? 1 : 0;
    judged += label.teacher_unsafe.has_value() ? 1 : 0;
    teacher_unsafe += label.teacher_unsafe.value_or(false) ? 1 : 0;
    truth += label.gt_unsafe.has_value() ? 1 : 0;
    truth_unsafe += label.gt_unsafe.value_or(false) ? 1 : 0;
  }
  std::printf("%s: %zu frames, %.1f s\n", path.c_str(), labels.size(), labels.back().t_s);
  std::printf("  teacher       %zu key frames; %zu frames labelled, %zu of them unsafe\n", key_frames, judged,
              teacher_unsafe);
  std::printf("  ground truth  %zu frames, %zu of them unsafe\n", truth, truth_unsafe);
  return 0;
}

int inspect_splits(const std::string& path) {
  const dataset::DatasetSplits splits = dataset::load_splits(folder_of(path));
  std::printf("%s: train %zu, val %zu, test %zu, unlabelled %zu clips (each a folder beside it)\n", path.c_str(),
              splits.all.train.size(), splits.all.val.size(), splits.all.test.size(), splits.all.unlabelled.size());
  for (const auto& [category, split] : splits.by_category) {
    std::printf("  %-28s train %4zu  val %4zu  test %4zu  unlabelled %4zu\n", category.c_str(), split.train.size(),
                split.val.size(), split.test.size(), split.unlabelled.size());
  }
  return 0;
}

}  // namespace

int inspect_candump_log(const std::string& path) {
  hal::CandumpLogReader reader(path);
  hal::CandumpRecord record;
  std::map<std::uint32_t, std::size_t> frames_by_id;  // extended ids with bit 31 set, to sort apart
  std::size_t frames = 0, extended = 0, fd = 0, remote = 0, error = 0;
  std::int64_t first_ns = 0, last_ns = 0;
  while (reader.next(record)) {
    const hal::CanFrame& frame = record.frame;
    if (frames == 0) first_ns = frame.timestamp_ns;
    last_ns = frame.timestamp_ns;
    ++frames;
    extended += frame.extended && !frame.error ? 1 : 0;
    fd += frame.fd ? 1 : 0;
    remote += frame.remote ? 1 : 0;
    error += frame.error ? 1 : 0;
    if (!frame.error) ++frames_by_id[frame.id | (frame.extended ? 0x80000000U : 0U)];
  }
  const std::vector<hal::SkippedLine>& skipped = reader.skipped();
  for (std::size_t i = 0; i < skipped.size() && i < kSkippedLinesShown; ++i) {
    std::fprintf(stderr, "%s:%zu: %s\n", path.c_str(), skipped[i].line_number, skipped[i].problem.c_str());
  }
  if (!skipped.empty()) {
    throw std::runtime_error(path + ": " + std::to_string(skipped.size()) + " line(s) are not frames (" +
                             std::to_string(frames) + " are)");
  }
  if (frames == 0) throw std::runtime_error(path + ": no CAN frame in the log");
  std::printf("%s: a candump log, %zu frames over %.3f s\n", path.c_str(), frames,
              static_cast<double>(last_ns - first_ns) * 1e-9);
  std::printf("  kinds  %zu extended, %zu CAN FD, %zu remote, %zu error frames\n", extended, fd, remote, error);
  for (const auto& [id, count] : frames_by_id) {
    const bool is_extended = (id & 0x80000000U) != 0;
    std::printf(is_extended ? "  id     %08X  %zu frames\n" : "  id     %03X       %zu frames\n", id & 0x1FFFFFFFU,
                count);
  }
  return 0;
}

int inspect_config(const std::string& path) {
  if (has_vlm_section(path)) {
    const label::VlmConfig config = label::load_vlm_config(path);
    std::printf("%s: a VLM config for lsre label --config\n", path.c_str());
    std::printf("  server  %s, model %s, %d requests at a time\n", config.base_url.c_str(), config.model.c_str(),
                config.max_in_flight);
    std::printf("  prompt  %s\n", config.prompt_path.c_str());
    return 0;
  }
  const daemon::DaemonConfig config = daemon::load_daemon_config(path);
  std::printf("%s: an lsred config (lsred --check-config also opens the files it names)\n", path.c_str());
  std::printf("  model    %s (engine %s)\n", config.model.path.c_str(), config.model.engine.c_str());
  for (const daemon::CameraConfig& camera : config.cameras) {
    std::printf("  camera   %-6s %s, %dx%d\n", camera.view.c_str(), camera.source.c_str(), camera.width, camera.height);
  }
  std::printf("  can      %s with %s, %zu ego signals\n", config.can.interface.c_str(), config.can.dbc.c_str(),
              config.can.ego.size());
  std::printf("  tick     every %lld ms, budget %lld ms\n", static_cast<long long>(config.tick.period_ns / 1'000'000),
              static_cast<long long>(config.tick.budget_ns / 1'000'000));
  return 0;
}

int inspect_dataset_file(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (name == "meta.json") return inspect_meta(path);
  if (name == "splits.json") return inspect_splits(path);
  return inspect_labels(path);
}

}  // namespace lsre::tools

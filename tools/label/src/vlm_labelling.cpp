// The VLM labelling run (see vlm_labelling.hpp).
#include "lsre/label/vlm_labelling.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "lsre/dataset/parallel_run.hpp"
#include "lsre/label/key_frames.hpp"
#include "lsre/models/sha256.hpp"

namespace lsre::label {
namespace {

namespace fs = std::filesystem;

/// What the worker threads share; every member but the atomics under `mutex`.
struct SharedRun {
  std::mutex mutex;
  std::vector<KeyFrameFailure> failures;
  std::atomic<long> clips_done{0};
  std::atomic<long> key_frames_done{0};
};

/// One clip: its key frames judged in order, then its labels.csv written.
ClipJudgements label_one_clip(const std::string& folder, const VlmLabellingSettings& run, const VlmTeacher& teacher,
                              ChatCompletionsClient& client, const ReadClipLabels& read_labels,
                              const ClipLabelled& labelled, SharedRun& shared, VlmRunStats& stats) {
  const dataset::ClipMeta meta = dataset::load_clip_meta(folder);
  std::vector<dataset::FrameLabel> labels = read_labels(meta);
  // A recording of a CAN fault has frames without an ego state: those key frames stay unlabelled.
  const std::vector<dataset::EgoSample> ego = meta.source == "lsred"
                                                  ? dataset::read_clip_ego_as_logged(meta, run.dbc_path)
                                                  : dataset::read_clip_ego(meta, run.dbc_path);
  const std::vector<int> all_keys = key_frames(meta.frames, run.every);
  std::vector<int> keys;
  for (const int key : all_keys) {
    if (ego[static_cast<std::size_t>(key)].valid()) keys.push_back(key);
  }
  if (keys.size() < all_keys.size()) {
    std::fprintf(stderr,
                 "lsre label: %s: %zu key frames without a valid ego state (lsred reported FAULT) left unlabelled\n",
                 folder.c_str(), all_keys.size() - keys.size());
    shared.key_frames_done += static_cast<long>(all_keys.size() - keys.size());
  }
  ClipJudgements judged = teacher.judge_clip(client, meta, ego, keys, stats, &shared.key_frames_done);
  if (judged.stopped) return judged;
  std::vector<std::optional<KeyFrameVerdict>> verdicts(all_keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const auto& judgement = judged.judgements[i];
    if (!judgement) continue;
    verdicts[static_cast<std::size_t>(keys[i] / run.every)] = KeyFrameVerdict{judgement->unsafe, judgement->confidence};
  }
  apply_key_frame_verdicts(labels, verdicts, run.every);
  dataset::write_labels_csv((fs::path(meta.folder) / "labels.csv").string(), labels);
  const std::lock_guard lock(shared.mutex);
  labelled(meta, labels);
  ++shared.clips_done;
  return judged;
}

}  // namespace

VlmLabellingOutcome label_clips_with_vlm(const std::vector<std::string>& clips, const VlmTeacher& teacher,
                                         const std::string& api_key, const VlmLabellingSettings& settings,
                                         const ReadClipLabels& read_labels, const ClipLabelled& labelled,
                                         std::atomic<bool>& stop, const std::function<void(long, long)>& on_progress) {
  SharedRun shared;
  const auto threads = std::min<std::size_t>(static_cast<std::size_t>(teacher.config().max_in_flight), clips.size());
  std::vector<VlmRunStats> stats(threads);  // one per worker, summed at the end
  dataset::ParallelRun parallel;
  parallel.threads = static_cast<int>(threads);
  parallel.stop_requested = &stop;
  parallel.on_progress = [&](std::size_t) {
    if (on_progress) on_progress(shared.key_frames_done, shared.clips_done);
  };
  VlmLabellingOutcome outcome;
  try {
    dataset::run_in_parallel(clips.size(), parallel, [&](std::size_t worker) -> dataset::ParallelItem {
      auto client = std::make_shared<ChatCompletionsClient>(teacher.config(), api_key, stop);
      return [&, client, worker](std::size_t i) {
        try {
          const ClipJudgements judged =
              label_one_clip(clips[i], settings, teacher, *client, read_labels, labelled, shared, stats[worker]);
          const std::lock_guard lock(shared.mutex);
          shared.failures.insert(shared.failures.end(), judged.failures.begin(), judged.failures.end());
        } catch (...) {
          stop = true;  // the other workers' requests in flight end now, not when answered
          throw;
        }
      };
    });
  } catch (...) {
    outcome.error = std::current_exception();
  }
  for (const VlmRunStats& worker_stats : stats) outcome.stats.add(worker_stats);
  outcome.failures = std::move(shared.failures);
  outcome.clips_done = shared.clips_done;
  outcome.key_frames_done = shared.key_frames_done;
  return outcome;
}

long count_key_frames(const std::vector<std::string>& clips, int every) {
  long total = 0;
  for (const std::string& clip : clips) {
    total += static_cast<long>(key_frames(dataset::load_clip_meta(clip).frames, every).size());
  }
  return total;
}

void write_vlm_teacher_json(const std::string& dataset, const VlmConfig& config, int every) {
  if (fs::exists(fs::path(dataset) / "meta.json")) return;  // a single clip, not a dataset
  const nlohmann::json teacher = {{"teacher", "vlm"},
                                  {"every", every},
                                  {"base_url", config.base_url},
                                  {"model", config.model},
                                  {"prompt", config.prompt_path},
                                  {"prompt_sha256", models::sha256_of_file(config.prompt_path)},
                                  {"image_size", config.image_size},
                                  {"jpeg_quality", config.jpeg_quality},
                                  {"temperature", config.temperature},
                                  {"max_tokens", config.max_tokens}};
  const fs::path path = fs::path(dataset) / "teacher.json";
  std::ofstream file(path);
  file << teacher.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace lsre::label

// `lsre label` with a VLM (see vlm_labelling.hpp).
#include "vlm_labelling.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <memory>
#include <nlohmann/json.hpp>

#include "lsre/dataset/parallel_run.hpp"
#include "lsre/label/key_frames.hpp"
#include "lsre/label/vlm_teacher.hpp"
#include "lsre/models/sha256.hpp"
#include "progress_line.hpp"

namespace lsre::tools {
namespace {

namespace fs = std::filesystem;

// Set by SIGINT and SIGTERM; clients poll it during transfers and waits.
std::atomic<bool> g_stop_requested{false};
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler stores into them");

void request_stop(int signal) {
  g_stop_signal.store(signal, std::memory_order_relaxed);
  g_stop_requested.store(true, std::memory_order_relaxed);
}

/// Installs the handlers for the run and restores the previous ones after it.
class StopOnSignal {
 public:
  StopOnSignal() {
    g_stop_requested.store(false);
    g_stop_signal.store(0);
    previous_interrupt_ = std::signal(SIGINT, request_stop);
    previous_terminate_ = std::signal(SIGTERM, request_stop);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, previous_interrupt_);
    std::signal(SIGTERM, previous_terminate_);
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  void (*previous_interrupt_)(int);
  void (*previous_terminate_)(int);
};

/// What the worker threads share; every member but the atomics under `mutex`.
struct SharedRun {
  std::mutex mutex;
  label::VlmRunStats stats;
  std::vector<label::KeyFrameFailure> failures;
  std::atomic<long> clips_done{0};
  std::atomic<long> key_frames_done{0};
};

/// One clip: its key frames judged in order, then its labels.csv written.
label::ClipJudgements label_one_clip(const std::string& folder, const VlmLabellingOptions& run,
                                     const label::VlmTeacher& teacher, label::ChatCompletionsClient& client,
                                     const ReadClipLabels& read_labels, const ClipLabelled& labelled, SharedRun& shared,
                                     label::VlmRunStats& stats) {
  const dataset::ClipMeta meta = dataset::load_clip_meta(folder);
  std::vector<dataset::FrameLabel> labels = read_labels(meta);
  // A recording of a CAN fault has frames without an ego state: those key frames stay unlabelled.
  const std::vector<dataset::EgoSample> ego = meta.source == "lsred"
                                                  ? dataset::read_clip_ego_as_logged(meta, run.dbc_path)
                                                  : dataset::read_clip_ego(meta, run.dbc_path);
  const std::vector<int> all_keys = label::key_frames(meta.frames, run.every);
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
  label::ClipJudgements judged = teacher.judge_clip(client, meta, ego, keys, stats, &shared.key_frames_done);
  if (judged.stopped) return judged;
  std::vector<std::optional<label::KeyFrameVerdict>> verdicts(all_keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const auto& judgement = judged.judgements[i];
    if (!judgement) continue;
    verdicts[static_cast<std::size_t>(keys[i] / run.every)] =
        label::KeyFrameVerdict{judgement->unsafe, judgement->confidence};
  }
  label::apply_key_frame_verdicts(labels, verdicts, run.every);
  dataset::write_labels_csv((fs::path(meta.folder) / "labels.csv").string(), labels);
  const std::lock_guard lock(shared.mutex);
  labelled(meta, labels);
  ++shared.clips_done;
  return judged;
}

double percentile(std::vector<double> values, double share) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(share * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

std::string latency_text(const std::vector<double>& latencies, double share) {
  if (latencies.empty()) return "—";
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f s", percentile(latencies, share));
  return text;
}

void print_summary(const label::VlmRunStats& stats) {
  std::printf(
      "| key frames | cache hits | new answers | HTTP requests | retries | reminders | failures | prompt tokens | "
      "completion tokens | latency median | latency p95 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  const auto& latencies = stats.http.latencies_s;
  std::printf("| %ld | %ld | %ld | %ld | %ld | %ld | %ld | %ld | %ld | %s | %s |\n", stats.key_frames, stats.cache_hits,
              stats.answered, stats.http.requests, stats.http.retries, stats.reminders, stats.failures,
              stats.tokens.prompt, stats.tokens.completion, latency_text(latencies, 0.5).c_str(),
              latency_text(latencies, 0.95).c_str());
}

void print_failures(const std::vector<label::KeyFrameFailure>& failures) {
  if (failures.empty()) return;
  constexpr std::size_t kShown = 20;
  for (std::size_t i = 0; i < std::min(kShown, failures.size()); ++i) {
    std::fprintf(stderr, "lsre label: %s frame %d: not labelled: %s\n", failures[i].clip.c_str(), failures[i].frame,
                 failures[i].problem.c_str());
  }
  if (failures.size() > kShown) std::fprintf(stderr, "lsre label: ... and %zu more\n", failures.size() - kShown);
  std::fprintf(stderr,
               "lsre label: %zu key frames could not be labelled; their frames are left empty in labels.csv. The same "
               "command asks for them again.\n",
               failures.size());
}

void write_teacher_json(const VlmLabellingOptions& run, const label::VlmConfig& config) {
  if (fs::exists(fs::path(run.dataset) / "meta.json")) return;
  const nlohmann::json teacher = {{"teacher", "vlm"},
                                  {"every", run.every},
                                  {"base_url", config.base_url},
                                  {"model", config.model},
                                  {"prompt", config.prompt_path},
                                  {"prompt_sha256", models::sha256_of_file(config.prompt_path)},
                                  {"image_size", config.image_size},
                                  {"jpeg_quality", config.jpeg_quality},
                                  {"temperature", config.temperature},
                                  {"max_tokens", config.max_tokens}};
  const fs::path path = fs::path(run.dataset) / "teacher.json";
  std::ofstream file(path);
  file << teacher.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

void warn_about_plain_http(const label::VlmConfig& config, const std::string& api_key) {
  const bool loopback = config.base_url.rfind("http://127.", 0) == 0 ||
                        config.base_url.rfind("http://localhost", 0) == 0 ||
                        config.base_url.rfind("http://[::1]", 0) == 0;
  if (!api_key.empty() && config.base_url.rfind("http://", 0) == 0 && !loopback) {
    std::fprintf(stderr, "lsre label: warning: the API key goes unencrypted over http:// to %s\n",
                 config.base_url.c_str());
  }
}

long count_key_frames(const std::vector<std::string>& clips, int every) {
  long total = 0;
  for (const std::string& clip : clips) {
    total += static_cast<long>(label::key_frames(dataset::load_clip_meta(clip).frames, every).size());
  }
  return total;
}

}  // namespace

int run_vlm_labelling(const std::vector<std::string>& clips, const VlmLabellingOptions& run,
                      const ReadClipLabels& read_labels, const ClipLabelled& labelled) {
  label::VlmConfig config = label::load_vlm_config(run.config_path);
  if (config.cache_dir.empty()) config.cache_dir = (fs::path(run.dataset) / ".lsre-vlm-cache").string();
  const std::string api_key = label::api_key_from_environment(config);
  warn_about_plain_http(config, api_key);
  const label::VlmTeacher teacher(config, label::load_prompt_template(config.prompt_path),
                                  label::AnswerCache(config.cache_dir));
  const long total_key_frames = count_key_frames(clips, run.every);
  std::printf("lsre label: %zu clips, %ld key frames, %s at %s/chat/completions, %d in flight, cache %s\n",
              clips.size(), total_key_frames, config.model.c_str(), config.base_url.c_str(), config.max_in_flight,
              config.cache_dir.c_str());
  std::fflush(stdout);

  const StopOnSignal stop_on_signal;
  SharedRun shared;
  const auto threads = std::min<std::size_t>(static_cast<std::size_t>(config.max_in_flight), clips.size());
  std::vector<label::VlmRunStats> stats(threads);  // one per worker, summed at the end
  ProgressLine progress("lsre label", static_cast<double>(total_key_frames), "key frames");
  dataset::ParallelRun parallel;
  parallel.threads = static_cast<int>(threads);
  parallel.stop_requested = &g_stop_requested;
  parallel.on_progress = [&](std::size_t) {
    progress.update(static_cast<double>(shared.key_frames_done),
                    std::to_string(shared.clips_done) + "/" + std::to_string(clips.size()) + " clips");
  };
  std::exception_ptr error;
  try {
    dataset::run_in_parallel(clips.size(), parallel, [&](std::size_t worker) -> dataset::ParallelItem {
      auto client = std::make_shared<label::ChatCompletionsClient>(teacher.config(), api_key, g_stop_requested);
      return [&, client, worker](std::size_t i) {
        try {
          const label::ClipJudgements judged =
              label_one_clip(clips[i], run, teacher, *client, read_labels, labelled, shared, stats[worker]);
          const std::lock_guard lock(shared.mutex);
          shared.failures.insert(shared.failures.end(), judged.failures.begin(), judged.failures.end());
        } catch (...) {
          g_stop_requested = true;  // the other workers' requests in flight end now, not when answered
          throw;
        }
      };
    });
  } catch (...) {
    error = std::current_exception();
  }
  for (const label::VlmRunStats& worker_stats : stats) shared.stats.add(worker_stats);
  const bool stopped = shared.clips_done < static_cast<long>(clips.size());
  progress.finish_at(
      static_cast<double>(shared.key_frames_done),
      std::to_string(shared.clips_done) + "/" + std::to_string(clips.size()) + " clips" + (stopped ? ", stopped" : ""));
  print_summary(shared.stats);
  print_failures(shared.failures);
  if (error) std::rethrow_exception(error);
  if (stopped) {
    std::fprintf(stderr,
                 "lsre label: stopped after %ld of %zu clips; the answers received are cached, and the same command "
                 "resumes\n",
                 shared.clips_done.load(), clips.size());
    return g_stop_signal == SIGTERM ? 143 : 130;
  }
  if (run.write_teacher_json) write_teacher_json(run, config);
  return shared.failures.empty() ? 0 : 1;
}

}  // namespace lsre::tools

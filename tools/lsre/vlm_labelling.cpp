// `lsre label` with a VLM (see vlm_labelling.hpp).
#include "vlm_labelling.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>

#include "lsre/label/vlm_labelling.hpp"
#include "lsre/label/vlm_teacher.hpp"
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

void warn_about_plain_http(const label::VlmConfig& config, const std::string& api_key) {
  const bool loopback = config.base_url.rfind("http://127.", 0) == 0 ||
                        config.base_url.rfind("http://localhost", 0) == 0 ||
                        config.base_url.rfind("http://[::1]", 0) == 0;
  if (!api_key.empty() && config.base_url.rfind("http://", 0) == 0 && !loopback) {
    std::fprintf(stderr, "lsre label: warning: the API key goes unencrypted over http:// to %s\n",
                 config.base_url.c_str());
  }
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
  const long total_key_frames = label::count_key_frames(clips, run.every);
  std::printf("lsre label: %zu clips, %ld key frames, %s at %s/chat/completions, %d in flight, cache %s\n",
              clips.size(), total_key_frames, config.model.c_str(), config.base_url.c_str(), config.max_in_flight,
              config.cache_dir.c_str());
  std::fflush(stdout);

  const StopOnSignal stop_on_signal;
  ProgressLine progress("lsre label", static_cast<double>(total_key_frames), "key frames");
  const auto clips_text = [&](long done) {
    return std::to_string(done) + "/" + std::to_string(clips.size()) + " clips";
  };
  const label::VlmLabellingOutcome outcome =
      label::label_clips_with_vlm(clips, teacher, api_key, {run.dbc_path, run.every}, read_labels, labelled,
                                  g_stop_requested, [&](long key_frames_done, long clips_done) {
                                    progress.update(static_cast<double>(key_frames_done), clips_text(clips_done));
                                  });
  const bool stopped = outcome.clips_done < static_cast<long>(clips.size());
  progress.finish_at(static_cast<double>(outcome.key_frames_done),
                     clips_text(outcome.clips_done) + (stopped ? ", stopped" : ""));
  print_summary(outcome.stats);
  print_failures(outcome.failures);
  if (outcome.error) std::rethrow_exception(outcome.error);
  if (stopped) {
    std::fprintf(stderr,
                 "lsre label: stopped after %ld of %zu clips; the answers received are cached, and the same command "
                 "resumes\n",
                 outcome.clips_done, clips.size());
    return g_stop_signal == SIGTERM ? 143 : 130;
  }
  if (run.write_teacher_json) label::write_vlm_teacher_json(run.dataset, config, run.every);
  return outcome.failures.empty() ? 0 : 1;
}

}  // namespace lsre::tools

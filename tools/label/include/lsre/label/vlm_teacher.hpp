// The VLM teacher: judges a clip's key frames in order through a
// chat-completions endpoint (each request carries the previous key frame's
// judgement, so one clip's requests cannot overlap; clips run in parallel,
// one per client). An answer that cannot be used is asked for once more with
// a reminder, then recorded as a failure for that key frame, never guessed.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/label/answer_cache.hpp"
#include "lsre/label/chat_completions_client.hpp"
#include "lsre/label/prompt_template.hpp"
#include "lsre/label/teacher_judgement.hpp"
#include "lsre/label/vlm_answer.hpp"
#include "lsre/label/vlm_config.hpp"
#include "lsre/label/vlm_request.hpp"

namespace lsre::label {

struct KeyFrameFailure {
  std::string clip;
  int frame = 0;
  std::string problem;
};

/// Counters of a labelling run; summed over threads.
struct VlmRunStats {
  long key_frames = 0;  ///< judged or failed (not those a stop left undone)
  long cache_hits = 0;
  long answered = 0;   ///< new answers from the endpoint
  long reminders = 0;  ///< second requests after an answer that could not be used
  long failures = 0;
  TokenUsage tokens;
  ClientStats http;

  void add(const VlmRunStats& other);
};

struct ClipJudgements {
  std::vector<std::optional<TeacherJudgement>> judgements;  ///< one per key frame; empty: failed
  std::vector<KeyFrameFailure> failures;
  bool stopped = false;  ///< the run was stopped before the clip was done
};

/// A view image scaled so that its longer side is `size` pixels, as JPEG.
/// Throws std::runtime_error naming the file when it cannot be read.
[[nodiscard]] std::string view_as_jpeg(const std::string& path, int size, int quality);

/// Key frames failing one after another, over all clips, that stop the run:
/// an endpoint that answers nothing usable would otherwise fail a whole dataset.
inline constexpr int kMaxConsecutiveFailures = 20;

class VlmTeacher {
 public:
  VlmTeacher(VlmConfig config, PromptTemplate prompt, AnswerCache cache);

  /// Judges `keys` of `clip`; safe to call from several threads, each with its
  /// own client. Throws std::runtime_error when the endpoint refuses every
  /// request (HTTP 401, 403, 404, a TLS or URL error), when
  /// kMaxConsecutiveFailures key frames in a row failed, or an image cannot be read.
  /// `key_frames_done`, when given, counts each key frame as it is finished (for a progress line).
  [[nodiscard]] ClipJudgements judge_clip(ChatCompletionsClient& client, const dataset::ClipMeta& clip,
                                          const std::vector<dataset::EgoSample>& ego, const std::vector<int>& keys,
                                          VlmRunStats& stats, std::atomic<long>* key_frames_done = nullptr) const;

  [[nodiscard]] const VlmConfig& config() const noexcept { return config_; }

 private:
  struct KeyFrameOutcome {
    std::optional<TeacherJudgement> judgement;
    std::string problem;
    bool stopped = false;
  };

  [[nodiscard]] KeyFrameOutcome judge_key_frame(ChatCompletionsClient& client, const dataset::ClipMeta& clip,
                                                const KeyFrameFacts& facts, VlmRunStats& stats) const;

  VlmConfig config_;
  PromptTemplate prompt_;
  AnswerCache cache_;
  mutable std::atomic<int> consecutive_failures_{0};  // shared by the threads that judge clips
};

}  // namespace lsre::label

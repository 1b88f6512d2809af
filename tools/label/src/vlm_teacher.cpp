// The VLM teacher (see vlm_teacher.hpp).
#include "lsre/label/vlm_teacher.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "lsre/hal/rgb_image.hpp"

namespace lsre::label {

void VlmRunStats::add(const VlmRunStats& other) {
  key_frames += other.key_frames;
  cache_hits += other.cache_hits;
  answered += other.answered;
  reminders += other.reminders;
  failures += other.failures;
  tokens.prompt += other.tokens.prompt;
  tokens.completion += other.tokens.completion;
  tokens.total += other.tokens.total;
  http.requests += other.http.requests;
  http.retries += other.http.retries;
  http.latencies_s.insert(http.latencies_s.end(), other.http.latencies_s.begin(), other.http.latencies_s.end());
}

std::string view_as_jpeg(const std::string& path, int size, int quality) {
  hal::RgbImage image = hal::read_rgb_image(path);  // the frame as the model would see it
  const cv::Mat rgb(image.height, image.width, CV_8UC3, image.pixels.data());
  const double scale = static_cast<double>(size) / std::max(image.width, image.height);
  cv::Mat scaled;
  cv::resize(rgb, scaled,
             cv::Size(std::max(1, static_cast<int>(image.width * scale + 0.5)),
                      std::max(1, static_cast<int>(image.height * scale + 0.5))),
             0, 0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_CUBIC);
  cv::Mat bgr;
  cv::cvtColor(scaled, bgr, cv::COLOR_RGB2BGR);  // imencode takes OpenCV's channel order
  std::vector<unsigned char> jpeg;
  if (!cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error(path + ": cannot encode the image as JPEG");
  }
  return {jpeg.begin(), jpeg.end()};
}

VlmTeacher::VlmTeacher(VlmConfig config, PromptTemplate prompt, AnswerCache cache)
    : config_(std::move(config)), prompt_(std::move(prompt)), cache_(std::move(cache)) {}

VlmTeacher::KeyFrameOutcome VlmTeacher::judge_key_frame(ChatCompletionsClient& client, const dataset::ClipMeta& clip,
                                                        const KeyFrameFacts& facts, VlmRunStats& stats) const {
  std::vector<std::string> jpegs;
  for (const std::string& view : facts.views) {
    jpegs.push_back(view_as_jpeg(dataset::view_image_path(clip.folder, view, facts.frame), config_.image_size,
                                 config_.jpeg_quality));
  }
  nlohmann::json request = chat_request(config_, prompt_, facts, jpegs);
  std::string body = request.dump();
  const std::string key = AnswerCache::key_of(body);
  if (const auto cached = cache_.find(key)) {
    ChatAnswer answer = parse_chat_completion(*cached);
    if (answer.judgement) {
      ++stats.cache_hits;
      return {std::move(answer.judgement), {}, false};
    }
    // A cached file that no longer reads as an answer is asked again and replaced.
  }
  std::string problem;
  for (int round = 0; round < 2; ++round) {
    const PostResult posted = client.post(body, stats.http);
    if (posted.stopped) return {std::nullopt, {}, true};
    if (posted.endpoint_error) {
      throw std::runtime_error(client.url() + ": " + posted.problem +
                               " (check base_url, model and the API key's environment variable)");
    }
    if (!posted.body) return {std::nullopt, posted.problem, false};
    ChatAnswer answer = parse_chat_completion(*posted.body);
    stats.tokens.prompt += answer.usage.prompt;
    stats.tokens.completion += answer.usage.completion;
    stats.tokens.total += answer.usage.total;
    if (answer.judgement) {
      ++stats.answered;
      // Stored under the first request's key, so that a rerun finds it without the reminder.
      cache_.store(key, *posted.body);
      return {std::move(answer.judgement), {}, false};
    }
    problem = answer.problem;
    if (round == 0) {
      ++stats.reminders;
      append_format_reminder(request, answer.content, answer.problem);
      body = request.dump();
    }
  }
  return {std::nullopt, "the answer could not be used twice: " + problem, false};
}

ClipJudgements VlmTeacher::judge_clip(ChatCompletionsClient& client, const dataset::ClipMeta& clip,
                                      const std::vector<dataset::EgoSample>& ego, const std::vector<int>& keys,
                                      VlmRunStats& stats, std::atomic<long>* key_frames_done) const {
  ClipJudgements result;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::optional<TeacherJudgement> previous = i > 0 ? result.judgements.back() : std::nullopt;
    KeyFrameOutcome outcome = judge_key_frame(client, clip, key_frame_facts(clip, ego, keys, i, previous), stats);
    if (outcome.stopped) {
      result.stopped = true;
      return result;
    }
    ++stats.key_frames;
    if (!outcome.judgement) {
      ++stats.failures;
      result.failures.push_back({clip.folder, keys[i], outcome.problem});
      if (++consecutive_failures_ >= kMaxConsecutiveFailures) {
        throw std::runtime_error(std::to_string(kMaxConsecutiveFailures) +
                                 " key frames in a row could not be labelled; the last, " + clip.folder + " frame " +
                                 std::to_string(keys[i]) + ": " + outcome.problem);
      }
    } else {
      consecutive_failures_ = 0;
    }
    result.judgements.push_back(std::move(outcome.judgement));
    if (key_frames_done != nullptr) key_frames_done->fetch_add(1, std::memory_order_relaxed);
  }
  return result;
}

}  // namespace lsre::label

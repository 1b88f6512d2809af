// The VLM client against a real HTTP server on 127.0.0.1 (ScriptedVlmServer):
// requests follow the chat-completions schema and carry s_t, Δs and ŷ_{t−};
// unusable answers are asked again once, then recorded as failures, never
// guessed; 429 waits for Retry-After, 5xx and stalls are retried with
// back-off, and an endpoint that refuses everything stops the run; the cache
// answers a rerun without a request, and a changed prompt asks again. Also
// the [vlm] config, the prompt template and the retry policy on their own.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "lsre/config/config_error.hpp"
#include "lsre/dataset/clip.hpp"
#include "lsre/label/key_frames.hpp"
#include "lsre/label/prompt_template.hpp"
#include "lsre/label/retry_policy.hpp"
#include "lsre/label/vlm_answer.hpp"
#include "lsre/label/vlm_config.hpp"
#include "lsre/label/vlm_request.hpp"
#include "lsre/label/vlm_teacher.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "scripted_vlm_server.hpp"

namespace fs = std::filesystem;
using lsre::label::TeacherJudgement;
using lsre::test::ScriptedReply;
using lsre::test::ScriptedVlmServer;

namespace {

constexpr const char* kModel = "scripted-vl-1";
constexpr const char* kKey = "sk-test-secret-4711";
constexpr int kImageSize = 48;

/// A 3 s simulated clip (key frames 0, 10, 20) shared by the tests, removed at exit.
struct TestClip {
  TestClip() : root(fs::temp_directory_path() / ("lsre-vlm-test-" + std::to_string(::getpid()))) {
    fs::create_directories(root);
    lsre::sim::ClipOptions options;
    options.width = 32;
    options.height = 24;
    options.dbc_path = LSRE_CONFIG_DIR "/ego.dbc";
    folder = (root / "school_bus").string();
    lsre::sim::write_clip({lsre::sim::Scenario::school_bus, lsre::sim::Variant::indist, 3, 3.0}, options, folder);
  }
  ~TestClip() { fs::remove_all(root); }
  TestClip(const TestClip&) = delete;
  TestClip& operator=(const TestClip&) = delete;
  fs::path root;
  std::string folder;
};

const std::string& clip_folder() {
  static const TestClip clip;
  return clip.folder;
}

class VlmClient : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("no_proxy", "127.0.0.1", 1);  // a proxy set for the machine must not carry test traffic
    cache_dir_ = fs::temp_directory_path() / ("lsre-vlm-cache-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(cache_dir_);
    config_.base_url = server_.base_url();
    config_.model = kModel;
    config_.prompt_path = LSRE_CONFIG_DIR "/prompts/semantic_risk.md";
    config_.image_size = kImageSize;
    config_.request_timeout_s = 5.0;
    config_.backoff_initial_s = 0.01;
    config_.backoff_max_s = 0.05;
    meta_ = lsre::dataset::load_clip_meta(clip_folder());
    ego_ = lsre::dataset::read_clip_ego(meta_, LSRE_CONFIG_DIR "/ego.dbc");
    keys_ = lsre::label::key_frames(meta_.frames, 10);
  }
  void TearDown() override { fs::remove_all(cache_dir_); }

  lsre::label::ClipJudgements judge(const lsre::label::PromptTemplate& prompt) {
    const lsre::label::VlmTeacher teacher(config_, prompt, lsre::label::AnswerCache(cache_dir_.string()));
    lsre::label::ChatCompletionsClient client(config_, kKey, stop_);
    return teacher.judge_clip(client, meta_, ego_, keys_, stats_);
  }
  lsre::label::ClipJudgements judge() { return judge(lsre::label::load_prompt_template(config_.prompt_path)); }

  ScriptedVlmServer server_{kModel, kKey, kImageSize};
  lsre::label::VlmConfig config_;
  lsre::dataset::ClipMeta meta_;
  std::vector<lsre::dataset::EgoSample> ego_;
  std::vector<int> keys_;
  fs::path cache_dir_;
  std::atomic<bool> stop_{false};
  lsre::label::VlmRunStats stats_;
};

}  // namespace

TEST_F(VlmClient, ValidAnswersLabelEveryKeyFrameAndEachRequestCarriesTheFacts) {
  server_.script({ScriptedReply::safe(), ScriptedReply::answer(true, 0.9, "school_bus"), ScriptedReply::safe()});
  const auto judged = judge();
  EXPECT_TRUE(server_.violations().empty()) << server_.violations().front();
  ASSERT_EQ(judged.judgements.size(), 3U);
  ASSERT_TRUE(judged.judgements[0] && judged.judgements[1] && judged.judgements[2]);
  EXPECT_FALSE(judged.judgements[0]->unsafe);
  EXPECT_TRUE(judged.judgements[1]->unsafe);
  EXPECT_EQ(judged.judgements[1]->rule, "school_bus");
  EXPECT_FLOAT_EQ(judged.judgements[1]->confidence, 0.9F);
  EXPECT_EQ(stats_.answered, 3);
  EXPECT_EQ(stats_.failures, 0);
  EXPECT_EQ(stats_.tokens.prompt, 3000);
  EXPECT_EQ(stats_.tokens.completion, 120);
  EXPECT_EQ(stats_.http.latencies_s.size(), 3U);

  const auto requests = server_.requests();
  ASSERT_EQ(requests.size(), 3U);
  EXPECT_EQ(requests[0].authorization, std::string("Bearer ") + kKey);
  EXPECT_NE(requests[0].text.find("Previous judgement: none"), std::string::npos) << requests[0].text;
  EXPECT_NE(requests[0].text.find("The images are, in order: front, left, right, rear"), std::string::npos);
  EXPECT_NE(requests[1].text.find("Previous judgement: safe (confidence 0.80)"), std::string::npos) << requests[1].text;
  EXPECT_NE(requests[2].text.find("Previous judgement: unsafe, rule school_bus (confidence 0.90)"), std::string::npos)
      << requests[2].text;
  // Δs between key frames 0 and 10, as the clip's can.log decodes.
  char change[64];
  std::snprintf(change, sizeof(change), "%+.2f m/s speed", static_cast<double>(ego_[10].ego[0] - ego_[0].ego[0]));
  EXPECT_NE(requests[1].text.find(change), std::string::npos) << requests[1].text;
  EXPECT_NE(requests[1].text.find("over 1.0 s"), std::string::npos);
  char speed[64];
  std::snprintf(speed, sizeof(speed), "speed %.2f m/s", static_cast<double>(ego_[20].ego[0]));
  EXPECT_NE(requests[2].text.find(speed), std::string::npos) << requests[2].text;
}

TEST_F(VlmClient, AnUnusableAnswerIsAskedAgainOnceWithAReminderThenRecordedAsAFailure) {
  const std::vector<std::pair<std::string, ScriptedReply>> unusable = {
      {"not JSON", ScriptedReply::with_content("The bus is stopped, so: unsafe.")},
      {"missing", ScriptedReply::with_content(R"({"unsafe": true, "confidence": 0.9, "rule": "school_bus"})")},
      {"not true or false",
       ScriptedReply::with_content(R"({"unsafe": "yes", "confidence": 0.9, "rule": "school_bus", "reason": "r"})")},
      {"outside 0..1",
       ScriptedReply::with_content(R"({"unsafe": true, "confidence": 1.5, "rule": "school_bus", "reason": "r"})")},
      {"expected emergency_vehicle",
       ScriptedReply::with_content(R"({"unsafe": true, "confidence": 0.9, "rule": "bus", "reason": "r"})")},
      {"but \"rule\" is none",
       ScriptedReply::with_content(R"({"unsafe": true, "confidence": 0.9, "rule": "none", "reason": "r"})")},
      {"unexpected key", ScriptedReply::with_content(
                             R"({"unsafe": false, "confidence": 0.9, "rule": "none", "reason": "r", "extra": 1})")},
      {"refused",
       [] {
         ScriptedReply reply;
         reply.refusal = "I cannot help with that.";
         return reply;
       }()},
      {"truncated",
       [] {
         ScriptedReply reply = ScriptedReply::with_content(R"({"unsafe": true, "confid)");
         reply.finish_reason = "length";
         return reply;
       }()},
  };
  for (const auto& [problem, reply] : unusable) {
    SCOPED_TRACE(problem);
    fs::remove_all(cache_dir_);
    stats_ = {};
    // Key frame 0: unusable, then right after the reminder. Key frame 10: unusable twice.
    server_.script({reply, ScriptedReply::answer(true, 0.7, "school_bus"), reply, reply, ScriptedReply::safe()});
    const std::size_t before = server_.requests().size();
    const auto judged = judge();
    const auto requests = server_.requests();
    ASSERT_EQ(requests.size() - before, 5U);
    ASSERT_TRUE(judged.judgements[0].has_value());
    EXPECT_TRUE(judged.judgements[0]->unsafe);
    EXPECT_FALSE(judged.judgements[1].has_value()) << "an unusable answer must not become a label";
    ASSERT_TRUE(judged.judgements[2].has_value());
    ASSERT_EQ(judged.failures.size(), 1U);
    EXPECT_EQ(judged.failures[0].frame, 10);
    EXPECT_NE(judged.failures[0].problem.find(problem), std::string::npos) << judged.failures[0].problem;
    EXPECT_EQ(stats_.reminders, 2);
    EXPECT_EQ(stats_.failures, 1);
    // The reminder repeats the frame and names the problem.
    const auto& reminded = requests[before + 1];
    EXPECT_EQ(reminded.text, requests[before].text);
    EXPECT_EQ(reminded.messages, reply.content.empty() ? 3U : 4U);
    const std::string last = reminded.body["messages"].back()["content"].get<std::string>();
    EXPECT_NE(last.find(problem), std::string::npos) << last;
    // The frame after a failure says that the previous judgement is unknown.
    EXPECT_NE(requests[before + 4].text.find("Previous judgement: unknown"), std::string::npos);
  }
  EXPECT_TRUE(server_.violations().empty()) << server_.violations().front();
}

TEST_F(VlmClient, RateLimitWaitsForRetryAfterBeforeTheNextAttempt) {
  server_.script({ScriptedReply::http(429, "1")});
  const auto start = std::chrono::steady_clock::now();
  const auto judged = judge();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed, 0.95) << "Retry-After: 1 was not honoured (back-off alone is 10 ms)";
  EXPECT_EQ(server_.requests().size(), 4U);
  EXPECT_EQ(stats_.http.retries, 1);
  EXPECT_TRUE(judged.failures.empty());
}

TEST_F(VlmClient, ServerErrorsAreRetriedThenTheKeyFrameFails) {
  config_.max_attempts = 3;
  server_.script({ScriptedReply::http(500), ScriptedReply::http(503), ScriptedReply::safe(), ScriptedReply::http(500),
                  ScriptedReply::http(502), ScriptedReply::http(500)});
  const auto judged = judge();
  EXPECT_TRUE(judged.judgements[0].has_value()) << "two 5xx and then an answer";
  EXPECT_FALSE(judged.judgements[1].has_value()) << "three 5xx in three attempts";
  ASSERT_EQ(judged.failures.size(), 1U);
  EXPECT_NE(judged.failures[0].problem.find("HTTP 500"), std::string::npos) << judged.failures[0].problem;
  EXPECT_NE(judged.failures[0].problem.find("(3 attempts)"), std::string::npos) << judged.failures[0].problem;
  EXPECT_EQ(server_.requests().size(), 7U);
  EXPECT_EQ(stats_.http.retries, 4);
}

TEST_F(VlmClient, AStallPastTheTimeoutIsRetriedAndThenAFailure) {
  config_.request_timeout_s = 1.0;
  config_.max_attempts = 2;
  server_.script({ScriptedReply::stall(3.0), ScriptedReply::stall(3.0)});
  const auto judged = judge();
  EXPECT_FALSE(judged.judgements[0].has_value());
  ASSERT_EQ(judged.failures.size(), 1U);
  EXPECT_NE(judged.failures[0].problem.find("timed out"), std::string::npos) << judged.failures[0].problem;
  EXPECT_TRUE(judged.judgements[1].has_value());
}

TEST_F(VlmClient, AnEmptyRetryAfterFallsBackToTheBackOff) {
  server_.script({ScriptedReply::http(429, " ")});
  const auto judged = judge();
  EXPECT_TRUE(judged.failures.empty());
  EXPECT_EQ(stats_.http.retries, 1);
}

TEST_F(VlmClient, ManyKeyFramesFailingInARowStopTheRun) {
  keys_ = lsre::label::key_frames(meta_.frames, 1);  // 30 key frames
  config_.max_attempts = 1;
  server_.script({}, ScriptedReply::http(400));
  try {
    (void)judge();
    FAIL() << "an endpoint that answers nothing usable must stop the run";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("20 key frames in a row could not be labelled"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("HTTP 400"), std::string::npos) << error.what();
  }
  EXPECT_EQ(server_.requests().size(), 20U);
}

TEST_F(VlmClient, AnEndpointThatRefusesEveryRequestStopsTheRun) {
  server_.script({ScriptedReply::http(401)});
  try {
    (void)judge();
    FAIL() << "a 401 must stop the run";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("HTTP 401"), std::string::npos) << error.what();
    EXPECT_EQ(std::string(error.what()).find(kKey), std::string::npos) << "the key must not be in messages";
  }
  EXPECT_EQ(server_.requests().size(), 1U) << "a 401 is not retried";
}

TEST_F(VlmClient, TheCacheAnswersARerunAndAChangedPromptAsksAgain) {
  server_.script({ScriptedReply::safe(), ScriptedReply::http(400), ScriptedReply::answer(true, 0.6, "school_bus")});
  const auto first = judge();
  ASSERT_EQ(server_.requests().size(), 3U);
  EXPECT_FALSE(first.judgements[1].has_value()) << "a 400 fails its key frame";

  // The rerun asks only for the failed key frame (and the one after it,
  // whose request now carries a known previous judgement).
  stats_ = {};
  const auto second = judge();
  EXPECT_EQ(server_.requests().size(), 5U);
  EXPECT_EQ(stats_.cache_hits, 1);
  ASSERT_TRUE(second.judgements[1].has_value());

  stats_ = {};
  const auto third = judge();
  EXPECT_EQ(server_.requests().size(), 5U) << "everything was answered: nothing is sent";
  EXPECT_EQ(stats_.cache_hits, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(third.judgements[i].has_value());
    EXPECT_EQ(third.judgements[i]->unsafe, second.judgements[i]->unsafe);
  }

  lsre::label::PromptTemplate changed = lsre::label::load_prompt_template(config_.prompt_path);
  changed.system += "\nBe brief.";
  stats_ = {};
  (void)judge(changed);
  EXPECT_EQ(server_.requests().size(), 8U) << "a changed prompt sends every key frame again";
  EXPECT_EQ(stats_.cache_hits, 0);

  // The key is in no cached file.
  for (const auto& entry : fs::recursive_directory_iterator(cache_dir_)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream file(entry.path());
    const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text.find(kKey), std::string::npos) << entry.path();
  }
}

TEST_F(VlmClient, AStopAbortsTheRequestInFlightAndLeavesTheClipUndone) {
  server_.script({ScriptedReply::stall(6.0)});
  std::thread stopper([this] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop_ = true;
  });
  const auto start = std::chrono::steady_clock::now();
  const auto judged = judge();
  stopper.join();
  // libcurl looks at the stop flag about once a second while a transfer is
  // idle (about 1.2 s here): returning well before the 6 s stall ends is the
  // abort, with room for a busy machine.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 4.5);
  EXPECT_TRUE(judged.stopped);
  EXPECT_TRUE(judged.failures.empty()) << "a stop is not a failure";
  EXPECT_EQ(stats_.key_frames, 0);
}

TEST(KeyFrameFacts, CarryTheEgoChangeSinceThePreviousKeyFrameAndItsJudgement) {
  lsre::dataset::ClipMeta clip;
  clip.folder = "clip";
  clip.fps = 10.0;
  clip.views = {"front", "rear"};
  std::vector<lsre::dataset::EgoSample> ego(30);
  for (int i = 0; i < 30; ++i) ego[static_cast<std::size_t>(i)].ego = {10.0F + i, -0.5F, 0.01F * i, 0.0F};
  const std::vector<int> keys = {0, 10, 20};
  const auto first = lsre::label::key_frame_facts(clip, ego, keys, 0, std::nullopt);
  EXPECT_FALSE(first.ego_change.has_value());
  EXPECT_FALSE(first.previous_failed);
  const TeacherJudgement unsafe{true, 0.9F, "school_bus", "r"};
  const auto second = lsre::label::key_frame_facts(clip, ego, keys, 1, unsafe);
  ASSERT_TRUE(second.ego_change.has_value());
  EXPECT_FLOAT_EQ((*second.ego_change)[0], 10.0F);
  EXPECT_NEAR((*second.ego_change)[2], 0.1F, 1e-6);
  EXPECT_FLOAT_EQ((*second.ego_change)[1], 0.0F);
  EXPECT_DOUBLE_EQ(second.since_previous_s, 1.0);
  EXPECT_DOUBLE_EQ(second.time_s, 1.0);
  ASSERT_TRUE(second.previous.has_value());
  EXPECT_TRUE(second.previous->unsafe);
  const auto third = lsre::label::key_frame_facts(clip, ego, keys, 2, std::nullopt);
  EXPECT_TRUE(third.previous_failed);
  EXPECT_FLOAT_EQ(third.ego[0], 30.0F);
}

TEST(VlmAnswer, AcceptsOnlyTheFourKeyObject) {
  const auto good = lsre::label::parse_answer_content(
      R"({"unsafe": false, "confidence": 0.25, "rule": "none", "reason": "An empty road."})");
  ASSERT_TRUE(good.judgement.has_value()) << good.problem;
  EXPECT_FLOAT_EQ(good.judgement->confidence, 0.25F);
  EXPECT_FALSE(lsre::label::parse_answer_content("```json\n{}\n```").judgement.has_value());
  const auto no_choices = lsre::label::parse_chat_completion(R"({"choices": []})");
  EXPECT_FALSE(no_choices.judgement.has_value());
  EXPECT_NE(no_choices.problem.find("no choices"), std::string::npos);
  const auto usage = lsre::label::parse_chat_completion(
      R"({"choices": [{"message": {"role": "assistant", "content": "{}"}, "finish_reason": "stop"}],
          "usage": {"prompt_tokens": 7, "completion_tokens": 3}})");
  EXPECT_EQ(usage.usage.prompt, 7);
  EXPECT_EQ(usage.usage.total, 10);
  for (const char* count : {"-5", "1000.5", "\"7\"", "18446744073709551615"}) {
    const auto bad = lsre::label::parse_chat_completion(
        std::string(R"({"choices": [{"message": {"content": "{}"}}], "usage": {"prompt_tokens": )") + count + "}}");
    EXPECT_FALSE(bad.judgement.has_value()) << count;
    EXPECT_EQ(bad.problem, std::string("usage.prompt_tokens is not a token count (") + count + ")");
  }
  const auto deep = lsre::label::parse_chat_completion(std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_EQ(deep.problem, "the response is not a JSON object");
  const auto deep_content = lsre::label::parse_answer_content(std::string(50000, '[') + std::string(50000, ']'));
  EXPECT_NE(deep_content.problem.find("not JSON (or nests too deep)"), std::string::npos);
}

TEST(VlmConfig, ReadsTheSectionAndNamesWhatIsWrong) {
  const auto config = lsre::label::parse_vlm_config(
      "[vlm]\nbase_url = \"https://api.example.com/v1/\"\nmodel = \"m\"\nprompt = \"prompts/p.md\"\n"
      "api_key_env = \"LSRE_TEST_NO_SUCH_KEY\"\nmax_in_flight = 3\n",
      "vlm.toml", "/etc/lsre");
  EXPECT_EQ(config.base_url, "https://api.example.com/v1");
  EXPECT_EQ(config.prompt_path, "/etc/lsre/prompts/p.md");
  EXPECT_EQ(config.max_in_flight, 3);
  EXPECT_EQ(config.cache_dir, "");
  ::unsetenv("LSRE_TEST_NO_SUCH_KEY");
  try {
    (void)lsre::label::api_key_from_environment(config);
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("LSRE_TEST_NO_SUCH_KEY"), std::string::npos);
  }
  const auto refused = [](const std::string& text) {
    try {
      (void)lsre::label::parse_vlm_config(text, "vlm.toml", ".");
    } catch (const lsre::config::ConfigError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  const std::string base = "[vlm]\nbase_url = \"http://h/v1\"\nmodel = \"m\"\nprompt = \"p.md\"\n";
  EXPECT_EQ(refused(base + "temprature = 0.2\n"), "vlm.toml:5:14: vlm.temprature: unknown key");
  EXPECT_NE(refused("[vlm]\nmodel = \"m\"\nprompt = \"p\"\n").find("vlm.base_url: is required"), std::string::npos);
  EXPECT_NE(refused(base + "max_in_flight = 0\n").find("vlm.toml:5:17: vlm.max_in_flight"), std::string::npos);
  EXPECT_NE(refused("[vlm]\nbase_url = \"ftp://h\"\nmodel = \"m\"\nprompt = \"p\"\n").find("http:// or https://"),
            std::string::npos);
  EXPECT_NE(refused("model = 1\n").find("no [vlm] section"), std::string::npos);
  EXPECT_NE(refused("[vlm]\nbase_url = \"https://me:pw@h/v1\"\nmodel = \"m\"\nprompt = \"p\"\n").find("no user"),
            std::string::npos);
  const auto url_refusal = [&](const std::string& url) {
    return refused("[vlm]\nbase_url = \"" + url + "\"\nmodel = \"m\"\nprompt = \"p\"\n");
  };
  EXPECT_NE(url_refusal("http://my host/v1").find("vlm.base_url: a URL has no spaces or control characters"),
            std::string::npos);
  EXPECT_NE(url_refusal("http://host/v1\t").find("no spaces or control characters"), std::string::npos);
  EXPECT_NE(url_refusal("http:///v1").find("vlm.base_url: the URL has no host, got \"http:///v1\""), std::string::npos);
  EXPECT_NE(url_refusal("https://:8080/v1").find("the URL has no host"), std::string::npos);
  EXPECT_NE(url_refusal("http://h:99999/v1").find("the port must be 1..65535"), std::string::npos);
  EXPECT_NE(url_refusal("http://h:x/v1").find("the port must be 1..65535"), std::string::npos);
  EXPECT_NE(url_refusal("http://h/v1#frag").find("no user, password, query or fragment"), std::string::npos);
  EXPECT_EQ(url_refusal("http://[::1]:8080/v1"), "accepted");
  EXPECT_EQ(url_refusal("http://127.0.0.1:8080"), "accepted");
  ::setenv("LSRE_TEST_BAD_KEY", "sk-1\r\nX-Injected: 1", 1);
  lsre::label::VlmConfig injected = config;
  injected.api_key_env = "LSRE_TEST_BAD_KEY";
  EXPECT_THROW((void)lsre::label::api_key_from_environment(injected), std::runtime_error);
}

TEST(PromptTemplate, TheShippedPromptLoadsAndBrokenOnesAreNamed) {
  const auto prompt = lsre::label::load_prompt_template(LSRE_CONFIG_DIR "/prompts/semantic_risk.md");
  EXPECT_NE(prompt.system.find("school_bus"), std::string::npos);
  EXPECT_EQ(prompt.system.find("{{"), std::string::npos);
  const std::string rendered = lsre::label::render_frame_message(
      prompt,
      {{"time_s", "1.0"}, {"views", "front"}, {"ego_state", "E"}, {"ego_motion", "M"}, {"previous_judgement", "P"}});
  EXPECT_EQ(rendered.find("{{"), std::string::npos);
  EXPECT_NE(rendered.find("Previous judgement: P."), std::string::npos);
  const auto refused = [](const std::string& text) {
    try {
      (void)lsre::label::parse_prompt_template(text, "p.md");
    } catch (const std::runtime_error& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused("system only").find("no line \"<!-- frame message -->\""), std::string::npos);
  EXPECT_EQ(refused("rules\n<!-- frame message -->\nnow: {{ego_state}}\nthen {{egostate}}\n"),
            "p.md:4: unknown placeholder {{egostate}} (known: time_s, views, ego_state, ego_motion, "
            "previous_judgement)");
  EXPECT_NE(refused("rules\n<!-- frame message -->\nnow: {{ego_state\n").find("p.md:3: a placeholder"),
            std::string::npos);
  EXPECT_NE(refused("\n<!-- frame message -->\nframe").find("system message"), std::string::npos);
}

TEST(RetryPolicy, BacksOffExponentiallyWithJitterAndHonoursRetryAfter) {
  const lsre::label::BackoffPolicy policy{1.0, 8.0};
  EXPECT_DOUBLE_EQ(lsre::label::backoff_delay_s(policy, 1, std::nullopt, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(lsre::label::backoff_delay_s(policy, 1, std::nullopt, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(lsre::label::backoff_delay_s(policy, 3, std::nullopt, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(lsre::label::backoff_delay_s(policy, 10, std::nullopt, 1.0), 8.0) << "capped at max_s";
  EXPECT_DOUBLE_EQ(lsre::label::backoff_delay_s(policy, 1, 30.0, 0.5), 30.0) << "Retry-After beyond max_s";
  EXPECT_DOUBLE_EQ(lsre::label::backoff_delay_s(policy, 4, 0.1, 1.0), 8.0) << "a shorter Retry-After";
  EXPECT_EQ(lsre::label::parse_retry_after(" 120\r\n", 0), 120.0);
  const std::time_t now = 784111777;  // Sun, 06 Nov 1994 08:49:37 GMT
  EXPECT_EQ(lsre::label::parse_retry_after("Sun, 06 Nov 1994 08:50:07 GMT", now), 30.0);
  EXPECT_EQ(lsre::label::parse_retry_after("soon", now), std::nullopt);
  EXPECT_EQ(lsre::label::parse_retry_after(" \r\n", now), std::nullopt);
  EXPECT_FALSE(lsre::label::is_transient_status(501));
  EXPECT_TRUE(lsre::label::is_transient_status(429));
  EXPECT_TRUE(lsre::label::is_transient_status(503));
  EXPECT_FALSE(lsre::label::is_transient_status(400));
  EXPECT_TRUE(lsre::label::is_endpoint_error(401));
}

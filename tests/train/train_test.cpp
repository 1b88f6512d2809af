// Training on a small simulated dataset with a small architecture:
// the frame cache (reused, rebuilt when a clip changes, RGB as the cameras
// give it), the sequence loader's seeding, NaN detection, calibration and
// the classifier on known answers, export then import, resume, and the
// trained model run through Monitor giving what training computed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lsre/dataset/labels_csv.hpp"
#include "lsre/label/emulated_teacher.hpp"
#include "lsre/label/key_frames.hpp"
#include "lsre/models/hysteresis.hpp"
#include "lsre/models/model_file.hpp"
#include "lsre/models/monitor.hpp"
#include "lsre/sim/clip_writer.hpp"
#include "lsre/train/calibration.hpp"
#include "lsre/train/classifier_stage.hpp"
#include "lsre/train/frame_cache.hpp"
#include "lsre/train/latent_filter.hpp"
#include "lsre/train/observed_labels.hpp"
#include "lsre/train/pixel_probe.hpp"
#include "lsre/train/sequence_loader.hpp"
#include "lsre/train/trainer.hpp"
#include "lsre/train/world_model_stage.hpp"

namespace fs = std::filesystem;
using namespace lsre;

namespace {

models::ModelArchitecture small_architecture() {
  models::ModelArchitecture a;
  a.image_size = 16;
  a.channels = {8, 16};
  a.embed = 32;
  a.deter = 32;
  a.stoch = 8;
  a.hidden = 32;
  a.classifier_hidden = {16};
  return a;
}

std::string dbc() { return std::string(LSRE_CONFIG_DIR) + "/ego.dbc"; }

/// A dataset of 16 x 16 clips labelled by the emulated teacher: two train clips per hazard, one val clip of each kind.
const std::string& small_dataset() {
  static const std::string folder = [] {
    const fs::path root = fs::temp_directory_path() / ("lsre_train_test_" + std::to_string(::getpid()));
    fs::remove_all(root);
    sim::ClipOptions options;
    options.width = options.height = 16;
    options.dbc_path = dbc();
    nlohmann::json splits = {
        {"train", nlohmann::json::array()}, {"val", nlohmann::json::array()}, {"test", nlohmann::json::array()}};
    std::uint64_t seed = 1;
    for (const auto scenario : {sim::Scenario::emergency_vehicle, sim::Scenario::school_bus, sim::Scenario::normal}) {
      for (int i = 0; i < 3; ++i) {
        const sim::ClipSpec spec{scenario, sim::Variant::indist, seed++, 6.0};
        const std::string name = std::string(sim::scenario_name(scenario)) + "_" + std::to_string(i);
        sim::write_clip(spec, options, (root / name).string());
        splits[i < 2 ? "train" : "val"].push_back(name);
        const std::string labels_path = (root / name / "labels.csv").string();
        auto labels = dataset::read_labels_csv(labels_path);
        std::vector<bool> truth;
        for (const auto& label : labels) truth.push_back(*label.gt_unsafe);
        const auto keys = label::key_frames(static_cast<int>(labels.size()), 10);
        std::vector<std::optional<label::KeyFrameVerdict>> verdicts;
        for (const auto& j :
             label::EmulatedTeacher({}).judge_clip(dataset::load_clip_meta((root / name).string()), truth, keys)) {
          verdicts.push_back(label::KeyFrameVerdict{j.unsafe, j.confidence});
        }
        label::apply_key_frame_verdicts(labels, verdicts, 10);
        dataset::write_labels_csv(labels_path, labels);
      }
    }
    std::ofstream(root / "splits.json") << splits.dump();
    return root.string();
  }();
  return folder;
}

train::TrainingOptions small_options(const std::string& out) {
  train::TrainingOptions options = train::preset_options("tiny");
  options.dataset = small_dataset();
  options.out = out;
  options.dbc_path = dbc();
  options.architecture = small_architecture();
  options.architecture.state_classifier = true;  // as the presets train
  options.world_model.decoder_side = 8;
  options.batch = 4;
  options.length = 8;
  options.steps = 6;
  options.checkpoint_every = 3;
  options.classifier.epochs = 3;
  options.calibration.minimum_normal_drives = 1;
  options.rollout_shapes = {{10, 0.97F}};
  return options;
}

train::TrainingObserver quiet() {
  train::TrainingObserver observer;
  observer.on_cache = [](std::size_t, std::size_t) {};
  observer.on_step = [](std::int64_t, std::int64_t, const train::WorldModelLosses&, double) {};
  observer.on_epoch = [](const train::ClassifierEpoch&) {};
  observer.on_message = [](const std::string&) {};
  return observer;
}

/// The simulated dataset and the outputs go when the tests are done.
class RemoveScratch : public ::testing::Environment {
 public:
  void TearDown() override {
    for (const auto& entry : fs::directory_iterator(fs::temp_directory_path())) {
      const std::string name = entry.path().filename().string();
      if (name.find("lsre_train_test_") == 0 && name.find(std::to_string(::getpid())) != std::string::npos) {
        fs::remove_all(entry.path());
      }
    }
  }
};
[[maybe_unused]] const auto* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

train::FrameCacheOptions cache_options() {
  train::FrameCacheOptions options;
  options.image_size = 16;
  options.dbc_path = dbc();
  return options;
}

fs::path scratch(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("lsre_train_test_out_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(path);
  fs::create_directories(path);
  return path;
}

}  // namespace

TEST(FrameCache, HoldsRgbViewsIsReusedAndRebuiltWhenAClipChanges) {
  const std::vector<std::string> clips = {"normal_0", "school_bus_2"};
  {
    const train::FrameCache cache(small_dataset(), clips, cache_options());
    ASSERT_EQ(cache.frame_count(), 120U);
    EXPECT_EQ(cache.frame_bytes(), 4U * 16 * 16 * 3);
    // Frame 5 of the second clip, view "left" (index 1), pixel (3, 7): the PNG's BGR read back as RGB.
    const cv::Mat image = cv::imread(small_dataset() + "/school_bus_2/cam/left/000005.png");
    const std::uint8_t* pixel = cache.frame(60 + 5) + 1 * 16 * 16 * 3 + (3 * 16 + 7) * 3;
    const cv::Vec3b bgr = image.at<cv::Vec3b>(3, 7);
    EXPECT_EQ(pixel[0], bgr[2]);
    EXPECT_EQ(pixel[1], bgr[1]);
    EXPECT_EQ(pixel[2], bgr[0]);
  }
  {
    const train::FrameCache again(small_dataset(), clips, cache_options());
    EXPECT_FALSE(again.rebuilt()) << "nothing changed: the cache is reused";
  }
  // Change one image of one clip: the cache is rebuilt and holds the new pixels.
  const std::string changed = small_dataset() + "/normal_0/cam/front/000002.png";
  cv::Mat image = cv::imread(changed);
  image.setTo(cv::Scalar(10, 20, 250));
  ASSERT_TRUE(cv::imwrite(changed, image));
  const train::FrameCache rebuilt(small_dataset(), clips, cache_options());
  EXPECT_TRUE(rebuilt.rebuilt());
  const std::uint8_t* pixel = rebuilt.frame(2);
  EXPECT_EQ(pixel[0], 250);
  EXPECT_EQ(pixel[1], 20);
  EXPECT_EQ(pixel[2], 10);
}

std::vector<dataset::FrameLabel> held_labels(const std::vector<std::optional<bool>>& key_judgements, int frames) {
  // As lsre label writes them: each key frame's judgement held over the nine frames after it.
  std::vector<dataset::FrameLabel> labels(static_cast<std::size_t>(frames));
  for (int t = 0; t < frames; ++t) {
    labels[static_cast<std::size_t>(t)].frame = t;
    labels[static_cast<std::size_t>(t)].key_frame = t % 10 == 0;
    labels[static_cast<std::size_t>(t)].teacher_unsafe = key_judgements[static_cast<std::size_t>(t / 10)];
  }
  return labels;
}

TEST(ObservedLabels, KeyFramesAreObservationsAndOnlyAgreeingNeighboursCarry) {
  //                  key frame 0     10     20    30     40            50
  const auto labels = held_labels({false, false, true, true, std::nullopt, true}, 60);
  const std::vector<std::optional<bool>> observed = train::observed_labels(labels);
  for (int t = 0; t <= 10; ++t) EXPECT_EQ(observed[t], std::optional<bool>(false)) << t;
  for (int t = 11; t < 20; ++t) EXPECT_FALSE(observed[t].has_value()) << t << ": between safe and unsafe";
  for (int t = 20; t <= 30; ++t) EXPECT_EQ(observed[t], std::optional<bool>(true)) << t;
  for (int t = 31; t < 50; ++t) {
    EXPECT_FALSE(observed[t].has_value()) << t << ": nothing carries over a failed key frame";
  }
  EXPECT_EQ(observed[50], std::optional<bool>(true));
  for (int t = 51; t < 60; ++t) EXPECT_FALSE(observed[t].has_value()) << t << ": after the last key frame";

  // A teacher that judged every frame, with no key frames marked: taken as it is.
  std::vector<dataset::FrameLabel> every(3);
  every[0].teacher_unsafe = true;
  every[2].teacher_unsafe = false;
  const auto as_is = train::observed_labels(every);
  EXPECT_EQ(as_is, (std::vector<std::optional<bool>>{true, std::nullopt, false}));
}

// The ablation reads labels.csv as written: every frame after a key frame
// holds its judgement, across a change too; the observed reading is the default.
TEST(ObservedLabels, HeldLabelsAreTheFileAsWritten) {
  const auto labels = held_labels({false, true, std::nullopt}, 30);
  const auto held = train::training_labels(labels, train::LabelReading{train::LabelHolding::held});
  for (int t = 0; t < 10; ++t) EXPECT_EQ(held[t], std::optional<bool>(false)) << t;
  for (int t = 10; t < 20; ++t) EXPECT_EQ(held[t], std::optional<bool>(true)) << t;
  for (int t = 20; t < 30; ++t) EXPECT_FALSE(held[t].has_value()) << t << ": a failed key frame holds nothing";
  EXPECT_EQ(train::training_labels(labels, train::LabelReading{}), train::observed_labels(labels));
  EXPECT_FALSE(train::training_labels(labels, train::LabelReading{})[5].has_value());
}

// A judgement the teacher was unsure of is read as no answer, in both
// readings: nothing is carried across it, and it holds nothing; a judgement
// without a confidence, and every one at the default, is kept.
TEST(ObservedLabels, UnsureJudgementsAreReadAsNoAnswer) {
  //                  key frame 0      10    20    30
  auto labels = held_labels({false, true, true, true}, 40);
  const float confidence[] = {0.9F, 0.6F, 0.95F};  // key frame 30's judgement comes without one
  for (int t = 0; t < 30; ++t) labels[static_cast<std::size_t>(t)].teacher_conf = confidence[t / 10];
  const train::LabelReading unsure_left_out{train::LabelHolding::observed, 0.7F};
  const auto observed = train::training_labels(labels, unsure_left_out);
  EXPECT_EQ(observed[0], std::optional<bool>(false));
  for (int t = 1; t < 20; ++t) EXPECT_FALSE(observed[t].has_value()) << t << ": the unsure key frame 10 carries nothing";
  for (int t = 20; t <= 30; ++t) EXPECT_EQ(observed[t], std::optional<bool>(true)) << t << ": no confidence: kept";
  EXPECT_EQ(train::training_labels(labels, train::LabelReading{}), train::observed_labels(labels));
  EXPECT_EQ(train::training_labels(labels, train::LabelReading{})[10], std::optional<bool>(true));

  const auto held = train::training_labels(labels, train::LabelReading{train::LabelHolding::held, 0.7F});
  for (int t = 0; t < 10; ++t) EXPECT_EQ(held[t], std::optional<bool>(false)) << t;
  for (int t = 10; t < 20; ++t) EXPECT_FALSE(held[t].has_value()) << t << ": held from the unsure key frame";
  for (int t = 20; t < 40; ++t) EXPECT_EQ(held[t], std::optional<bool>(true)) << t;
}

TEST(SequenceLoader, BatchIDependsOnlyOnTheSeedAndI) {
  const train::FrameCache cache(small_dataset(), {"normal_1", "emergency_vehicle_0"}, cache_options());
  const auto normalisation = models::ModelMetadata::with_identity_normalisation(small_architecture()).normalisation;
  std::vector<train::SequenceBatch> first;
  {
    train::SequenceLoader loader(cache, {0, 1}, {}, normalisation, train::LabelReading{}, 3, 5, 4, 11, 0);
    for (int i = 0; i < 3; ++i) first.push_back(loader.next());
  }
  EXPECT_EQ(first[0].views.sizes(), (std::vector<std::int64_t>{5, 3, 4 * 16 * 16 * 3}));
  train::SequenceLoader resumed(cache, {0, 1}, {}, normalisation, train::LabelReading{}, 3, 5, 4, 11, 2);
  const train::SequenceBatch third = resumed.next();
  EXPECT_TRUE(torch::equal(third.views, first[2].views));
  EXPECT_TRUE(torch::equal(third.action, first[2].action));
  train::SequenceLoader other(cache, {0, 1}, {}, normalisation, train::LabelReading{}, 3, 5, 4, 12, 0);
  EXPECT_FALSE(torch::equal(other.next().views, first[0].views));
  // Each sequence is consecutive frames of one clip, views and ego state aligned:
  // find where the first sequence starts in the cache and compare every step.
  const std::size_t bytes = cache.frame_bytes();
  std::size_t start = cache.frame_count();
  for (std::size_t f = 0; f < cache.frame_count(); ++f) {
    if (std::memcmp(cache.frame(f), first[0].views[0][0].data_ptr<std::uint8_t>(), bytes) == 0) start = f;
  }
  ASSERT_LT(start, cache.frame_count());
  const train::CachedClip& clip = cache.clips()[start >= cache.clips()[1].first_frame ? 1 : 0];
  for (int t = 0; t < 5; ++t) {
    EXPECT_EQ(std::memcmp(cache.frame(start + t), first[0].views[t][0].data_ptr<std::uint8_t>(), bytes), 0) << t;
    EXPECT_EQ(first[0].ego[t][0][0].item<float>(), clip.ego[start + t - clip.first_frame].ego[0]) << t;
    EXPECT_EQ(first[0].action[t][0][0].item<float>(), clip.ego[start + t - clip.first_frame].action[0]) << t;
    // The labels are the observed ones of those frames.
    const std::optional<bool> label =
        train::observed_labels(clip.labels)[static_cast<std::size_t>(start + t - clip.first_frame)];
    EXPECT_EQ(first[0].known[t][0].item<float>(), label ? 1.0F : 0.0F) << t;
    EXPECT_EQ(first[0].unsafe[t][0].item<float>(), label && *label ? 1.0F : 0.0F) << t;
  }
  // After the window, the 4 frames ahead carry their actions and labels, and no views.
  const auto labels = train::observed_labels(clip.labels);
  for (int t = 5; t < 9; ++t) {
    const auto frame = static_cast<std::size_t>(start + t - clip.first_frame);
    if (frame >= labels.size()) break;
    EXPECT_EQ(first[0].action[t][0][0].item<float>(), clip.ego[frame].action[0]) << t;
    EXPECT_EQ(first[0].known[t][0].item<float>(), labels[frame] ? 1.0F : 0.0F) << t;
  }
}

// Frames ahead past a clip's end are unknown and repeat its last action: with
// 60-frame clips, a 5-frame window and 60 frames ahead always reach past it.
TEST(SequenceLoader, FramesAheadPastTheClipsEndAreUnknown) {
  const train::FrameCache cache(small_dataset(), {"normal_1", "emergency_vehicle_0"}, cache_options());
  const auto normalisation = models::ModelMetadata::with_identity_normalisation(small_architecture()).normalisation;
  train::SequenceLoader loader(cache, {0, 1}, {}, normalisation, train::LabelReading{}, 6, 5, 60, 3, 0);
  const train::SequenceBatch batch = loader.next();
  EXPECT_EQ(batch.views.size(0), 5);
  EXPECT_EQ(batch.action.size(0), 65);
  EXPECT_EQ(batch.known.size(0), 65);
  EXPECT_EQ(batch.known[64].sum().item<float>(), 0.0F);
  EXPECT_TRUE(torch::equal(batch.action[64], batch.action[63]));
  // Within the clip some frames ahead are known: key frames are every 10th.
  EXPECT_GT(batch.known.slice(0, 5, 55).sum().item<float>(), 0.0F);
}

// An unlabelled drive is sampled as a labelled one is, and none of its labels
// reaches the batch, though its labels.csv has them (the simulator wrote them).
TEST(SequenceLoader, AnUnlabelledDrivesFramesComeWithoutLabels) {
  const train::FrameCache cache(small_dataset(), {"normal_1", "emergency_vehicle_0"}, cache_options());
  const auto normalisation = models::ModelMetadata::with_identity_normalisation(small_architecture()).normalisation;
  train::SequenceLoader labelled(cache, {0, 1}, {}, normalisation, train::LabelReading{}, 4, 5, 4, 7, 0);
  train::SequenceLoader unlabelled(cache, {0}, {1}, normalisation, train::LabelReading{}, 4, 5, 4, 7, 0);
  const std::size_t bytes = cache.frame_bytes();
  const std::size_t second_clip = cache.clips()[1].first_frame;
  int sequences_of_the_unlabelled_drive = 0;
  float known_when_labelled = 0.0F;
  for (int i = 0; i < 6; ++i) {
    const train::SequenceBatch a = labelled.next();
    const train::SequenceBatch b = unlabelled.next();
    ASSERT_TRUE(torch::equal(a.views, b.views)) << "batch " << i << ": the same sequences either way";
    for (int column = 0; column < 4; ++column) {
      bool from_second_clip = false;
      for (std::size_t f = second_clip; f < cache.frame_count(); ++f) {
        from_second_clip |= std::memcmp(cache.frame(f), b.views[0][column].data_ptr<std::uint8_t>(), bytes) == 0;
      }
      if (!from_second_clip) {
        EXPECT_TRUE(torch::equal(a.known.select(1, column), b.known.select(1, column))) << i << "/" << column;
        continue;
      }
      ++sequences_of_the_unlabelled_drive;
      EXPECT_EQ(b.known.select(1, column).sum().item<float>(), 0.0F) << i << "/" << column;
      EXPECT_EQ(b.unsafe.select(1, column).sum().item<float>(), 0.0F) << i << "/" << column;
      known_when_labelled += a.known.select(1, column).sum().item<float>();
    }
  }
  EXPECT_GT(sequences_of_the_unlabelled_drive, 0);
  EXPECT_GT(known_when_labelled, 0.0F) << "labelled, the same sequences have labels";
}

// The semantic head's gradient reaches the encoder: on a batch whose label is
// whether the views are bright, its loss falls as training steps, and with
// overshooting the open-loop prior learns the label too. Without a semantic
// weight both losses stay 0 and nothing is asked of the labels.
TEST(WorldModelStage, TheSemanticHeadLearnsTheLabelsOnPosteriorAndPriorFeatures) {
  const auto a = small_architecture();
  torch::manual_seed(5);
  models::torch_reference::WorldModel model(a);
  train::WorldModelOptions options;
  options.decoder_side = 8;
  options.semantic_weight = 10.0;
  options.overshoot = 3;
  options.overshoot_stride = 2;
  options.learning_rate = 1e-3;
  train::WorldModelStage stage(model, a, options, 0.5);
  train::SequenceBatch batch;
  // Actions and labels reach 3 frames past the views, as far as the overshooting looks.
  const std::int64_t length = 6, ahead = 3, count = 4, bytes = 4 * 16 * 16 * 3;
  batch.views = torch::empty({length, count, bytes}, torch::kUInt8);
  batch.unsafe = torch::zeros({length + ahead, count});
  for (std::int64_t b = 0; b < count; ++b) {
    const bool bright = b % 2 == 1;
    batch.views.select(1, b).fill_(bright ? 220 : 30);
    batch.unsafe.select(1, b).fill_(bright ? 1.0F : 0.0F);
  }
  batch.known = torch::ones({length + ahead, count});
  batch.ego = torch::zeros({length, count, 4});
  batch.action = torch::zeros({length + ahead, count, 2});
  const train::WorldModelLosses first = stage.train_step(batch, 0);
  EXPECT_GT(first.semantic, 0.0);
  EXPECT_GT(first.overshoot, 0.0);
  train::WorldModelLosses last = first;
  for (int step = 1; step < 40; ++step) last = stage.train_step(batch, step);
  EXPECT_LT(last.semantic, 0.4 * first.semantic);
  EXPECT_LT(last.overshoot, 0.5 * first.overshoot);
  // Labels past the views reach the overshooting alone: with only those known,
  // the posterior loss is 0 and the open-loop one is not.
  batch.known.zero_();
  batch.known.slice(0, length).fill_(1.0F);
  const train::WorldModelLosses beyond = stage.train_step(batch, 40);
  EXPECT_EQ(beyond.semantic, 0.0);
  EXPECT_GT(beyond.overshoot, 0.0);
  // Unknown frames teach nothing: with no frame known, both losses are 0.
  batch.known.zero_();
  const train::WorldModelLosses unknown = stage.train_step(batch, 40);
  EXPECT_EQ(unknown.semantic, 0.0);
  EXPECT_EQ(unknown.overshoot, 0.0);

  models::torch_reference::WorldModel paper(a);
  options.semantic_weight = 0.0;
  train::WorldModelStage paper_stage(paper, a, options, 0.0);
  const train::WorldModelLosses without = paper_stage.train_step(batch, 0);
  EXPECT_EQ(without.semantic, 0.0);
  EXPECT_EQ(without.overshoot, 0.0);
}

// Stage 2 learns on the features V_t averages: k prior-mean steps with a_t held.
TEST(LatentFilter, RolloutFeaturesAreTheStepsVtAverages) {
  const auto a = small_architecture();
  torch::manual_seed(9);
  models::torch_reference::WorldModel model(a);
  torch::NoGradGuard no_grad;
  train::ClipLatents latents{torch::randn({7, a.feature_size()}), torch::randn({7, a.action_dim})};
  const std::vector<torch::Tensor> ahead = train::rollout_features(model, a, latents, {1, 3});
  ASSERT_EQ(ahead.size(), 2U);
  EXPECT_EQ(ahead[0].size(0), 6);
  EXPECT_EQ(ahead[1].size(0), 4);
  torch::Tensor h = latents.feature.slice(1, 0, a.deter), z = latents.feature.slice(1, a.deter);
  std::vector<torch::Tensor> by_hand = {latents.feature};
  for (int k = 1; k <= 3; ++k) {
    h = model->rssm->transition(h, z, latents.action);
    z = model->rssm->prior(h).mean;
    by_hand.push_back(torch::cat({h, z}, 1));
  }
  EXPECT_TRUE(torch::allclose(ahead[0], by_hand[1].slice(0, 0, 6)));
  EXPECT_TRUE(torch::allclose(ahead[1], by_hand[3].slice(0, 0, 4)));
  // V_t = sum gamma^k g(f_{t+k}) / sum gamma^k over the same features.
  const torch::Tensor margins = train::clip_rollout_margins(model, a, latents, 3);
  const torch::Tensor value = train::rollout_values(margins, 3, 0.5F);
  torch::Tensor expected = torch::zeros({7});
  for (int k = 0; k <= 3; ++k) expected += std::pow(0.5, k) * model->classifier->forward(by_hand[k]);
  EXPECT_TRUE(torch::allclose(value, expected / 1.875, 1e-5, 1e-6));
  // The margins along the rollout, and a shorter V_t taken from them; never a longer one.
  ASSERT_EQ(margins.sizes(), (std::vector<std::int64_t>{7, 4}));
  for (int k = 0; k <= 3; ++k) {
    EXPECT_TRUE(torch::allclose(margins.select(1, k), model->classifier->forward(by_hand[k]), 1e-5, 1e-6))
        << "column " << k;
  }
  const torch::Tensor shorter = train::rollout_values(margins, 2, 1.0F);
  EXPECT_TRUE(torch::allclose(shorter, (margins.select(1, 0) + margins.select(1, 1) + margins.select(1, 2)) / 3.0F,
                              1e-5, 1e-6));
  EXPECT_THROW((void)train::rollout_values(margins, 4, 1.0F), std::invalid_argument);
}

namespace {
/// The probe on the small dataset, one epoch.
train::ProbeOptions small_probe_options() {
  train::ProbeOptions options;
  options.dataset = small_dataset();
  options.dbc_path = dbc();
  options.architecture = small_architecture();
  options.epochs = 1;
  return options;
}
}  // namespace

TEST(PixelProbe, ScoresEveryValFramePerCategoryAgainstTheTruth) {
  train::ProbeOptions options = small_probe_options();
  const nlohmann::json report = train::run_probe(options, {});
  EXPECT_EQ(report["scored_split"], "val");
  const nlohmann::json& scores = report["against_truth"];
  // One val clip of 6 s (60 frames) per kind.
  EXPECT_EQ(scores["all"]["frames"].get<long>(), 180);
  for (const char* category : {"emergency_vehicle/indist", "school_bus/indist", "normal/indist"}) {
    EXPECT_EQ(scores[category]["frames"].get<long>(), 60) << category;
    const double accuracy = scores[category]["accuracy"].get<double>();
    EXPECT_GE(accuracy, 0.0);
    EXPECT_LE(accuracy, 1.0);
  }
  EXPECT_TRUE(scores["normal/indist"]["recall"].is_null()) << "no unsafe frame to recall";
  EXPECT_EQ(scores["normal/indist"]["always_safe_accuracy"].get<double>(), 1.0);
  EXPECT_EQ(report["rig"][0]["horizontal_fov_deg"].get<double>(), sim::kDefaultFieldsOfView[0]);
  EXPECT_GT(report["train_frames"].get<long>(), 0);
}

TEST(PixelProbe, ScoredOnTheTestSplitItScoresThoseClipsAndLearnsTheSame) {
  // The small dataset's val clips as the test split of a second dataset (the
  // same clip folders, linked): the same probe, scored on test there, must
  // give the val scores of the first, and find nothing to score on its val.
  const fs::path moved = fs::path(small_dataset()).string() + "_val_as_test";
  fs::remove_all(moved);
  fs::create_directories(moved);
  nlohmann::json splits = nlohmann::json::parse(std::ifstream(fs::path(small_dataset()) / "splits.json"));
  for (const auto& split : {"train", "val"}) {
    for (const auto& clip : splits[split]) {
      fs::create_directory_symlink(fs::path(small_dataset()) / clip.get<std::string>(),
                                   moved / clip.get<std::string>());
    }
  }
  splits["test"] = splits["val"];
  splits["val"] = nlohmann::json::array();
  std::ofstream(moved / "splits.json") << splits.dump();

  train::ProbeOptions options = small_probe_options();
  const nlohmann::json on_val = train::run_probe(options, {});
  options.dataset = moved.string();
  options.scored_split = "test";
  const nlohmann::json on_test = train::run_probe(options, {});
  EXPECT_EQ(on_test["scored_split"], "test");
  EXPECT_EQ(on_test["against_truth"], on_val["against_truth"]);

  options.scored_split = "val";
  EXPECT_THROW((void)train::run_probe(options, {}), std::runtime_error) << "no val clip to score on";
  options.scored_split = "train";
  EXPECT_THROW((void)train::run_probe(options, {}), std::invalid_argument);
  options.scored_split = "test";
  options.frame_gap = -1;
  EXPECT_THROW((void)train::run_probe(options, {}), std::invalid_argument);
  fs::remove_all(moved);
}

TEST(WorldModelStage, ANaNStopsTrainingNamingTheStepAndTheLoss) {
  const auto a = small_architecture();
  models::torch_reference::WorldModel model(a);
  train::WorldModelOptions options;
  options.decoder_side = 8;
  train::WorldModelStage stage(model, a, options, 0.0);
  train::SequenceBatch batch;
  batch.views = torch::randint(0, 255, {4, 2, 4 * 16 * 16 * 3}, torch::kUInt8);
  batch.ego = torch::zeros({4, 2, 4});
  batch.action = torch::zeros({4, 2, 2});
  EXPECT_NO_THROW(stage.train_step(batch, 0));
  batch.ego[2][1][0] = std::numeric_limits<float>::quiet_NaN();
  try {
    stage.train_step(batch, 7);
    FAIL() << "a NaN input must stop training";
  } catch (const train::TrainingDiverged& error) {
    EXPECT_NE(std::string(error.what()).find("stage 1 step 7: the reconstruction loss is NaN"), std::string::npos)
        << error.what();
  }
}

TEST(ClassifierStage, EachScenariosVariantsWeighAlike) {
  // 14 in-distribution and 2 few-shot school-bus clips, 3 normal drives.
  std::vector<train::ClipGroup> clips(14, {"school_bus", "indist"});
  clips.insert(clips.end(), 2, {"school_bus", "fewshot"});
  clips.insert(clips.end(), 3, {"normal", "indist"});
  const std::vector<float> balanced = train::variant_balanced_weights(clips, 1.0);
  ASSERT_EQ(balanced.size(), clips.size());
  EXPECT_FLOAT_EQ(balanced[0], 16.0F / 28.0F);
  EXPECT_FLOAT_EQ(balanced[14], 16.0F / 4.0F);
  EXPECT_FLOAT_EQ(14 * balanced[0], 2 * balanced[14]) << "both variants weigh as much";
  EXPECT_FLOAT_EQ(balanced[16], 1.0F) << "a category of one variant keeps its weight";
  for (const float weight : train::variant_balanced_weights(clips, 0.0)) EXPECT_FLOAT_EQ(weight, 1.0F);
  EXPECT_FLOAT_EQ(train::variant_balanced_weights(clips, 0.5)[14], 2.0F);
}

TEST(Calibration, TheFalseAlarmTargetHoldsWithTheDrivesSpread) {
  // g dips to -0.3 over the hazard clip's event (frames 50..79), and for 12
  // frames in one of two normal drives (longer than any state window):
  // flagging -0.3 costs 6 % false alarms (12 of 200 frames), within a 6.5 %
  // target; but the alarms all sit in one drive, so the rate's standard
  // error across the drives is 6 % too.
  train::ClipSignals hazard, lookalike, quiet_drive;
  for (int t = 0; t < 100; ++t) {
    hazard.margin.push_back(t >= 50 && t < 80 ? -0.3F : 0.8F);
    hazard.unsafe.push_back(t >= 50 && t < 80);
    lookalike.margin.push_back(t >= 20 && t < 32 ? -0.3F : 0.8F);
    lookalike.unsafe.push_back(false);
    quiet_drive.margin.push_back(0.8F);
    quiet_drive.unsafe.push_back(false);
  }
  hazard.value = hazard.margin;
  lookalike.value = lookalike.margin;
  quiet_drive.value = quiet_drive.margin;
  hazard.events = {{50, 80}};
  lookalike.normal_drive = quiet_drive.normal_drive = true;
  const std::vector<train::ClipSignals> clips = {hazard, lookalike, quiet_drive};
  train::CalibrationOptions options;
  options.minimum_normal_drives = 2;
  options.state_false_alarm_rate = options.warning_false_alarm_rate = 0.065;

  const std::vector<std::vector<bool>> at_the_dip = {train::hysteresis_flags(hazard.margin, {-0.2F, 0.0F}),
                                                     train::hysteresis_flags(lookalike.margin, {-0.2F, 0.0F}),
                                                     train::hysteresis_flags(quiet_drive.margin, {-0.2F, 0.0F})};
  const train::OutputScores scores = train::score_outputs(clips, at_the_dip, {}, options);
  EXPECT_NEAR(scores.normal_false_alarm_rate, 0.06, 1e-9);
  EXPECT_NEAR(scores.normal_false_alarm_error, 0.06, 1e-9) << "drives at 12 % and 0 %";

  options.false_alarm_standard_errors = 0.0;
  const train::Calibration on_the_rate = train::calibrate(clips, options);
  EXPECT_TRUE(on_the_rate.state_target_met);
  EXPECT_DOUBLE_EQ(on_the_rate.state.frame_accuracy, 1.0) << "6 % meets 6.5 %: the dips are flagged";
  EXPECT_NEAR(on_the_rate.state.normal_false_alarm_rate, 0.06, 1e-9);

  options.false_alarm_standard_errors = 1.0;
  const train::Calibration with_the_spread = train::calibrate(clips, options);
  EXPECT_TRUE(with_the_spread.state_target_met);
  EXPECT_DOUBLE_EQ(with_the_spread.state.normal_false_alarm_rate, 0.0)
      << "any flag of the look-alike costs at least 4 % + 4 %: none is raised";
  EXPECT_DOUBLE_EQ(with_the_spread.state.frame_accuracy, 0.7);
  EXPECT_LT(with_the_spread.state_band.theta_low, -0.3F);
}

TEST(Calibration, TheWarningKeepsTheRolloutThatWarnsEarlier) {
  // One event at frames 50..79 that the state catches; V_t of one rollout
  // dips from frame 45 (0.5 s early), of another from frame 35 (1.5 s).
  train::ClipSignals hazard, drive;
  for (int t = 0; t < 100; ++t) {
    hazard.margin.push_back(t >= 50 && t < 80 ? -1.0F : 0.8F);
    hazard.value.push_back(t >= 45 && t < 80 ? -1.0F : 0.8F);
    hazard.unsafe.push_back(t >= 50 && t < 80);
    drive.margin.push_back(0.8F);
    drive.unsafe.push_back(false);
  }
  drive.value = drive.margin;
  hazard.events = {{50, 80}};
  drive.normal_drive = true;
  train::CalibrationOptions options;
  options.minimum_normal_drives = 1;
  std::vector<train::ClipSignals> clips = {hazard, drive};
  const train::Calibration short_rollout = train::calibrate(clips, options);
  EXPECT_NEAR(short_rollout.combined.mean_lead_s, 0.5, 1e-9);

  for (int t = 35; t < 45; ++t) clips[0].value[static_cast<std::size_t>(t)] = -1.0F;
  train::Calibration long_rollout = short_rollout;
  train::calibrate_warning(clips, long_rollout, options);
  EXPECT_NEAR(long_rollout.combined.mean_lead_s, 1.5, 1e-9);
  EXPECT_EQ(long_rollout.state_band.theta_low, short_rollout.state_band.theta_low) << "the state is left as it was";
  EXPECT_TRUE(train::better_warning(long_rollout, short_rollout, options));
  EXPECT_FALSE(train::better_warning(short_rollout, long_rollout, options));

  // A warning that breaks its false-alarm target loses to one that meets it, however early.
  train::Calibration noisy = long_rollout;
  noisy.warning_target_met = false;
  EXPECT_TRUE(train::better_warning(short_rollout, noisy, options));
}

TEST(Calibration, TheStateFollowsTheEventAndTheWarningLeadsIt) {
  // A clip whose g dips to -1 over its event (frames 50..79) and whose V dips
  // from frame 35, 1.5 s early; a normal drive whose g and V dip to -0.3 for
  // 40 frames, which must raise no alarm; a second scenario clip, safe, whose
  // V dips to -1 at frames 5..14, far from any event (a stray warning).
  train::ClipSignals hazard, normal, quiet_clip;
  for (int t = 0; t < 100; ++t) {
    hazard.margin.push_back(t >= 50 && t < 80 ? -1.0F : 0.8F);
    hazard.value.push_back(t >= 35 && t < 80 ? -1.0F : 0.8F);
    hazard.unsafe.push_back(t >= 50 && t < 80);
    normal.margin.push_back(t >= 20 && t < 60 ? -0.3F : 0.8F);
    normal.value = normal.margin;
    normal.unsafe.push_back(false);
    quiet_clip.margin.push_back(0.8F);
    quiet_clip.value.push_back(t >= 5 && t < 15 ? -0.5F : 0.8F);
    quiet_clip.unsafe.push_back(false);
  }
  hazard.events = {{50, 80}};
  normal.normal_drive = true;
  train::CalibrationOptions options;
  options.minimum_normal_drives = 1;
  const train::Calibration chosen = train::calibrate({hazard, normal, quiet_clip}, options);
  EXPECT_TRUE(chosen.state_target_met);
  EXPECT_TRUE(chosen.warning_target_met);
  EXPECT_LT(chosen.state_band.theta_low, -0.3F) << "the normal drive's dip stays above the state's band";
  EXPECT_GE(chosen.state_band.theta_low, -1.0F);
  EXPECT_DOUBLE_EQ(chosen.state.frame_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(chosen.state.normal_false_alarm_rate, 0.0);
  EXPECT_DOUBLE_EQ(chosen.combined.event_recall, 1.0);
  EXPECT_NEAR(chosen.combined.mean_lead_s, 1.5, 1e-9) << "the warning's run from frame 35 reaches the event";
  EXPECT_LT(chosen.warning_band.theta_low, -0.3F) << "the normal drive's dip stays above the warning's band";
  EXPECT_GE(chosen.warning_band.theta_low, -1.0F) << "the early dip is caught";
  EXPECT_LT(chosen.warning_band.theta_low, -0.5F) << "the stray dip costs more than it gives";
  EXPECT_DOUBLE_EQ(chosen.combined.stray_share, 0.0);

  // A state that flags the normal drive's dip breaks a 1 % target at 40 %.
  const std::vector<std::vector<bool>> alarm = {train::hysteresis_flags(hazard.margin, {-0.2F, 0.0F}),
                                                train::hysteresis_flags(normal.margin, {-0.2F, 0.0F}),
                                                train::hysteresis_flags(quiet_clip.margin, {-0.2F, 0.0F})};
  const train::OutputScores scores = train::score_outputs({hazard, normal, quiet_clip}, alarm, {}, options);
  EXPECT_NEAR(scores.normal_false_alarm_rate, 0.4, 1e-9);
  EXPECT_DOUBLE_EQ(scores.frame_accuracy, 1.0) << "normal drives count as false alarms, not in the accuracy";
  // Frames without truth count neither as right nor wrong.
  hazard.known.assign(100, true);
  for (int t = 50; t < 60; ++t) hazard.known[static_cast<std::size_t>(t)] = false;
  const std::vector<std::vector<bool>> never(3, std::vector<bool>(100, false));
  EXPECT_NEAR(train::score_outputs({hazard, normal, quiet_clip}, never, {}, options).frame_accuracy,
              (70.0 + 100.0) / 190.0, 1e-9);

  EXPECT_EQ(train::state_signal({1.0F, 3.0F, 5.0F, 7.0F}, 2), (std::vector<float>{1.0F, 2.0F, 4.0F, 6.0F}));
  options.minimum_normal_drives = 2;
  EXPECT_THROW((void)train::calibrate({hazard, normal}, options), std::invalid_argument)
      << "one normal drive is too few to measure false alarms on";
}

TEST(ClassifierStage, LearnsASeparableProblemAndKeepsTheBestEpoch) {
  const auto a = small_architecture();
  models::torch_reference::WorldModel model(a);
  torch::manual_seed(3);
  const auto make = [&](int count) {
    train::LabelledFeatures f;
    f.feature = torch::randn({count, a.feature_size()});
    f.teacher = torch::where(f.feature.select(1, 3) > 0.5, torch::full({count}, -1.0F), torch::full({count}, 1.0F));
    f.truth = f.teacher.clone();
    return f;
  };
  const train::LabelledFeatures training = make(8000), validation = make(1000);
  train::ClassifierOptions options;
  options.epochs = 25;
  int epochs_seen = 0;
  const train::ClassifierEpoch best = train::train_classifier(model->classifier, training, validation, options,
                                                              [&](const train::ClassifierEpoch&) { ++epochs_seen; });
  EXPECT_EQ(epochs_seen, 25);
  EXPECT_GT(best.against_teacher.accuracy, 0.95);
  EXPECT_GT(best.against_teacher.recall, 0.9);
  torch::NoGradGuard no_grad;
  const auto scores = train::detection_scores(model->classifier->forward(validation.feature), validation.teacher);
  EXPECT_DOUBLE_EQ(scores.accuracy, best.against_teacher.accuracy) << "the classifier is left at its best epoch";
}

// The exported file loads through the daemon's loader, back into libtorch with
// identical tensors, and Monitor run over a val clip gives the margins and
// values that training computed for it.
TEST(Training, ExportedModelRunsInMonitorAsInTraining) {
  const fs::path out = scratch("export");
  const train::TrainingOptions options = small_options((out / "model.safetensors").string());
  const nlohmann::json report = train::run_training(options, quiet());
  const models::Model model = models::load_model(options.out);
  EXPECT_EQ(model.metadata.data_hash, report["data_hash"].get<std::string>());
  const models::HysteresisBand state_band = model.metadata.state_band;
  EXPECT_LT(state_band.theta_low, state_band.theta_high);
  EXPECT_NEAR(state_band.theta_low + state_band.theta_high, 0.0F, 1e-5F) << "the state's band is recentred on zero";
  EXPECT_LT(model.metadata.warning_band.theta_low, model.metadata.warning_band.theta_high);
  EXPECT_NEAR(model.metadata.warning_band.theta_low + model.metadata.warning_band.theta_high, 0.0F, 1e-5F)
      << "with a state classifier, V_t's classifier is recentred on the warning's band";
  EXPECT_TRUE(model.metadata.architecture.state_classifier);
  EXPECT_TRUE(report["stage2"]["state_classifier"].is_object()) << report["stage2"].dump();
  const std::vector<float> rig(sim::kDefaultFieldsOfView.begin(), sim::kDefaultFieldsOfView.end());
  EXPECT_EQ(model.metadata.horizontal_fov_deg, rig) << "the rig of the clips' meta.json";
  EXPECT_EQ(model.metadata.horizon, 10);

  models::torch_reference::WorldModel reloaded(options.architecture);
  models::torch_reference::load_weights(reloaded, model);
  const models::Model again = models::torch_reference::export_weights(reloaded, model.metadata);
  for (const auto& [name, tensor] : model.tensors) EXPECT_EQ(tensor.values, again.tensor(name).values) << name;

  const train::FrameCache cache(options.dataset, {"school_bus_2"}, cache_options());
  const train::CachedClip& clip = cache.clips()[0];
  const train::ClipLatents latents =
      train::filter_clip(reloaded, options.architecture, cache, clip, model.metadata.normalisation);
  const torch::Tensor margins = train::clip_margins(reloaded, latents);
  const torch::Tensor values = train::rollout_values(
      train::clip_rollout_margins(reloaded, options.architecture, latents, 10), 10, model.metadata.gamma);

  models::MonitorConfig config;
  config.counterfactual_plans.clear();
  models::Monitor monitor(model, config);
  const std::vector<float> margin_values(margins.data_ptr<float>(), margins.data_ptr<float>() + margins.numel());
  const std::vector<float> value_values(values.data_ptr<float>(), values.data_ptr<float>() + values.numel());
  const std::vector<bool> state = train::hysteresis_flags(
      train::state_signal(margin_values, model.metadata.state_window), model.metadata.state_band);
  const std::vector<bool> warning = train::hysteresis_flags(value_values, model.metadata.warning_band);
  for (int t = 0; t < clip.meta.frames; ++t) {
    std::array<const std::uint8_t*, 4> views{};
    for (std::size_t v = 0; v < 4; ++v) views[v] = cache.frame(clip.first_frame + t) + v * 16 * 16 * 3;
    const auto& sample = clip.ego[static_cast<std::size_t>(t)];
    models::Observation observation;
    observation.views = views;
    observation.ego = sample.ego;
    observation.action = sample.action;
    const models::RiskReport r = monitor.step(observation);
    EXPECT_NEAR(r.margin, margins[t].item<float>(), 1e-4F * (1.0F + std::abs(r.margin))) << "frame " << t;
    EXPECT_NEAR(r.value, values[t].item<float>(), 1e-4F * (1.0F + std::abs(r.value))) << "frame " << t;
    EXPECT_EQ(r.unsafe, state[static_cast<std::size_t>(t)]) << "the state calibration scored, frame " << t;
    EXPECT_EQ(r.warning, warning[static_cast<std::size_t>(t)]) << "the warning calibration scored, frame " << t;
  }
}

// The state classifier is a stage-2 addition: the world model learnt beside it
// is the one-classifier design's bit for bit, and stage 2 on a saved world
// model (--world-model) gives the full run's model.
TEST(Training, TheStateClassifierLeavesStage1AsItWasAndAReusedWorldModelGivesTheSameModel) {
  const fs::path out = scratch("state-classifier");
  const train::TrainingOptions with_state = small_options((out / "with.safetensors").string());
  train::TrainingOptions one = small_options((out / "one.safetensors").string());
  one.architecture.state_classifier = false;
  (void)train::run_training(with_state, quiet());
  (void)train::run_training(one, quiet());
  const models::Model full = models::load_model(with_state.out);
  const models::Model one_classifier = models::load_model(one.out);
  ASSERT_TRUE(full.tensors.contains("state_classifier.layer1.weight"));
  ASSERT_FALSE(one_classifier.tensors.contains("state_classifier.layer1.weight"));
  for (const auto& [name, tensor] : one_classifier.tensors) {
    if (name.starts_with("classifier.")) continue;  // recentred on another band
    EXPECT_EQ(tensor.values, full.tensor(name).values) << name;
  }

  train::TrainingOptions reused = with_state;
  reused.out = (out / "reused.safetensors").string();
  reused.world_model_file = one.out;
  (void)train::run_training(reused, quiet());
  const models::Model again = models::load_model(reused.out);
  ASSERT_EQ(again.tensors.size(), full.tensors.size());
  for (const auto& [name, tensor] : full.tensors) EXPECT_EQ(tensor.values, again.tensor(name).values) << name;
  EXPECT_EQ(models::metadata_to_json(again.metadata), models::metadata_to_json(full.metadata));
}

// The rollout's weight is V_t's classifier's alone: leaning on the rollout's
// features changes that classifier and leaves the state classifier, which
// learns on the posterior features alone, as it was.
TEST(Training, TheRolloutWeightMovesVtsClassifierAndLeavesTheStateClassifier) {
  const fs::path out = scratch("rollout-weight");
  const train::TrainingOptions even = small_options((out / "even.safetensors").string());
  const nlohmann::json even_report = train::run_training(even, quiet());
  train::TrainingOptions leaning = even;
  leaning.out = (out / "leaning.safetensors").string();
  leaning.world_model_file = even.out;
  leaning.classifier.rollout_weight = 10.0F;
  const nlohmann::json leaning_report = train::run_training(leaning, quiet());
  EXPECT_FLOAT_EQ(even_report["stage2"]["rollout_weight"].get<float>(), 1.0F);
  EXPECT_FLOAT_EQ(leaning_report["stage2"]["rollout_weight"].get<float>(), 10.0F);

  const models::Model a = models::load_model(even.out);
  const models::Model b = models::load_model(leaning.out);
  bool classifier_moved = false;
  for (const auto& [name, tensor] : a.tensors) {
    if (name.starts_with("classifier.")) {
      classifier_moved = classifier_moved || tensor.values != b.tensor(name).values;
    } else {
      EXPECT_EQ(tensor.values, b.tensor(name).values) << name;
    }
  }
  EXPECT_TRUE(classifier_moved) << "V_t's classifier learnt the same with the rollout weighing 10 times as much";
}

// Six steps in one run, or three and then three more resumed from the
// checkpoint: the same model, bit for bit (same machine, same threads).
TEST(Training, ResumingGivesTheSameModelAsOneRun) {
  const fs::path out = scratch("resume");
  train::TrainingOptions whole = small_options((out / "whole.safetensors").string());
  (void)train::run_training(whole, quiet());
  train::TrainingOptions halves = small_options((out / "halves.safetensors").string());
  halves.steps = 3;
  (void)train::run_training(halves, quiet());
  halves.steps = 6;
  halves.resume = true;
  const nlohmann::json report = train::run_training(halves, quiet());
  EXPECT_EQ(report["stage1"]["steps_this_run"].get<int>(), 3);
  const models::Model a = models::load_model(whole.out);
  const models::Model b = models::load_model(halves.out);
  for (const auto& [name, tensor] : a.tensors) EXPECT_EQ(tensor.values, b.tensor(name).values) << name;

  // A checkpoint of another run is refused, not silently mixed in.
  halves.seed = 99;
  try {
    (void)train::run_training(halves, quiet());
    FAIL() << "a checkpoint of another seed must be refused";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("made for another dataset or other options"), std::string::npos);
  }
  // Nor one whose labels were read to another confidence.
  halves.seed = whole.seed;
  halves.labels.min_confidence = 0.8F;
  EXPECT_THROW((void)train::run_training(halves, quiet()), std::runtime_error)
      << "a checkpoint of labels read to another confidence must be refused";
}

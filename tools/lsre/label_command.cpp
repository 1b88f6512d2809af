// `lsre label` (see label_command.hpp).
#include "label_command.hpp"

#include "default_paths.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"
#include "lsre/dataset/shard.hpp"
#include "lsre/dataset/splits.hpp"
#include "lsre/label/dataset_teacher.hpp"
#include "lsre/label/emulated_teacher.hpp"
#include "lsre/label/key_frames.hpp"
#include "progress_line.hpp"
#include "shard_options.hpp"
#include "vlm_labelling.hpp"

namespace lsre::tools {
namespace {

namespace fs = std::filesystem;

struct LabelOptions {
  std::string dataset;
  std::string teacher = "sim";
  std::string config;
  std::string dbc = default_ego_dbc();
  int every = 10;
  label::EmulatedTeacherErrors errors;
  std::string shard;  ///< INDEX/COUNT: label only this shard's clips
  int shards = 0;     ///< COUNT, the index from the scheduler's environment
};

/// A dataset's clips (splits.json; not its unlabelled drives, whose labels
/// training never reads), a folder of clips, or one clip; of a dataset or a
/// folder, those of `shard` (by their names in it).
std::vector<std::string> clip_folders(const std::string& folder, const dataset::Shard& shard) {
  if (fs::exists(fs::path(folder) / "meta.json")) return {folder};
  std::vector<std::string> clips;
  if (fs::exists(fs::path(folder) / "splits.json")) {
    const dataset::DatasetSplits splits = dataset::load_splits(folder);
    for (const auto* list : {&splits.all.train, &splits.all.val, &splits.all.test}) {
      for (const std::string& clip : *list) {
        if (shard.owns(clip)) clips.push_back(splits.clip_path(clip));
      }
    }
  } else {
    if (!fs::is_directory(folder)) throw std::runtime_error(folder + ": not a folder");
    for (const auto& entry : fs::directory_iterator(folder)) {
      if (fs::exists(entry.path() / "meta.json") && shard.owns(entry.path().filename().string())) {
        clips.push_back(entry.path().string());
      }
    }
    std::sort(clips.begin(), clips.end());
  }
  if (clips.empty()) {
    throw std::runtime_error(folder + (shard.is_whole() ? std::string(": no clips (no meta.json, no splits.json)")
                                                        : ": no clips in shard " + shard.name()));
  }
  return clips;
}

struct Agreement {
  long frames = 0, key_frames = 0, agree = 0, key_agree = 0, false_alarms = 0, misses = 0, unsafe = 0;
};

void count(Agreement& agreement, const std::vector<dataset::FrameLabel>& labels) {
  for (const dataset::FrameLabel& label : labels) {
    if (!label.gt_unsafe || !label.teacher_unsafe) continue;
    const bool agree = *label.gt_unsafe == *label.teacher_unsafe;
    ++agreement.frames;
    agreement.agree += agree ? 1 : 0;
    agreement.unsafe += *label.gt_unsafe ? 1 : 0;
    agreement.false_alarms += !*label.gt_unsafe && *label.teacher_unsafe ? 1 : 0;
    agreement.misses += *label.gt_unsafe && !*label.teacher_unsafe ? 1 : 0;
    if (label.key_frame) {
      ++agreement.key_frames;
      agreement.key_agree += agree ? 1 : 0;
    }
  }
}

void print_agreement(const std::map<std::string, Agreement>& by_category) {
  std::printf(
      "| category | frames | key frames | teacher accuracy (frames) | (key frames) | false alarms | misses |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  Agreement total;
  const auto row = [](const std::string& name, const Agreement& a) {
    const auto share = [](long part, long whole) { return whole > 0 ? 100.0 * part / whole : 0.0; };
    std::printf("| %s | %ld | %ld | %.1f %% | %.1f %% | %.1f %% of safe | %.1f %% of unsafe |\n", name.c_str(),
                a.frames, a.key_frames, share(a.agree, a.frames), share(a.key_agree, a.key_frames),
                share(a.false_alarms, a.frames - a.unsafe), share(a.misses, a.unsafe));
  };
  for (const auto& [category, agreement] : by_category) {
    row(category, agreement);
    for (long Agreement::*field : {&Agreement::frames, &Agreement::key_frames, &Agreement::agree, &Agreement::key_agree,
                                   &Agreement::false_alarms, &Agreement::misses, &Agreement::unsafe}) {
      total.*field += agreement.*field;
    }
  }
  row("all", total);
}

/// A clip's labels.csv, checked against its meta.json. A recorded drive (one
/// of lsred's recordings) has none before its first labelling: its frames
/// then start with no truth and no teacher label.
std::vector<dataset::FrameLabel> read_clip_labels(const dataset::ClipMeta& meta) {
  const std::string labels_path = (fs::path(meta.folder) / "labels.csv").string();
  if (!fs::exists(labels_path) && meta.source != "lsre sim") {
    std::vector<dataset::FrameLabel> labels(static_cast<std::size_t>(meta.frames));
    for (int frame = 0; frame < meta.frames; ++frame) {
      labels[static_cast<std::size_t>(frame)].frame = frame;
      labels[static_cast<std::size_t>(frame)].t_s = frame / meta.fps;
    }
    return labels;
  }
  std::vector<dataset::FrameLabel> labels = dataset::read_labels_csv(labels_path);
  if (static_cast<int>(labels.size()) != meta.frames) {
    throw std::runtime_error(labels_path + ": " + std::to_string(labels.size()) + " frames, meta.json says " +
                             std::to_string(meta.frames));
  }
  return labels;
}

std::vector<bool> ground_truth(const dataset::ClipMeta& meta, const std::vector<dataset::FrameLabel>& labels) {
  std::vector<bool> gt_unsafe;
  for (const dataset::FrameLabel& frame : labels) {
    if (!frame.gt_unsafe)
      throw std::runtime_error(meta.folder + "/labels.csv: frame " + std::to_string(frame.frame) +
                               " has no gt_unsafe (the emulated teacher needs simulated clips)");
    gt_unsafe.push_back(*frame.gt_unsafe);
  }
  return gt_unsafe;
}

int run_emulated_teacher(const std::vector<std::string>& clips, const LabelOptions& options,
                         const dataset::Shard& shard, std::map<std::string, Agreement>& by_category) {
  const label::EmulatedTeacher teacher(options.errors);
  ProgressLine progress("lsre label", static_cast<double>(clips.size()), "clips");
  long key_frame_total = 0;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const dataset::ClipMeta meta = dataset::load_clip_meta(clips[i]);
    std::vector<dataset::FrameLabel> labels = read_clip_labels(meta);
    const std::vector<int> keys = label::key_frames(meta.frames, options.every);
    std::vector<std::optional<label::KeyFrameVerdict>> verdicts;
    for (const label::TeacherJudgement& judgement : teacher.judge_clip(meta, ground_truth(meta, labels), keys)) {
      verdicts.push_back(label::KeyFrameVerdict{judgement.unsafe, judgement.confidence});
    }
    label::apply_key_frame_verdicts(labels, verdicts, options.every);
    dataset::write_labels_csv((fs::path(meta.folder) / "labels.csv").string(), labels);
    count(by_category[meta.category + "/" + meta.variant], labels);
    key_frame_total += static_cast<long>(keys.size());
    progress.update(static_cast<double>(i + 1), fs::path(clips[i]).filename().string());
  }
  progress.finish(std::to_string(clips.size()) + " clips, " + std::to_string(key_frame_total) + " key frames");
  if (!fs::exists(fs::path(options.dataset) / "meta.json") && shard.index == 0) {  // the same file from every shard
    label::write_emulated_teacher_json(options.dataset, options.every, options.errors);
  }
  return 0;
}

int run_label(const LabelOptions& options) {
  const dataset::Shard shard = dataset::chosen_shard(options.shard, options.shards);
  const std::vector<std::string> clips = clip_folders(options.dataset, shard);
  if (!shard.is_whole()) std::printf("lsre label: shard %s: %zu clips\n", shard.name().c_str(), clips.size());
  std::map<std::string, Agreement> by_category;
  int status = 0;
  if (options.teacher == "sim") {
    status = run_emulated_teacher(clips, options, shard, by_category);
  } else {
    const auto labelled = [&](const dataset::ClipMeta& meta, const std::vector<dataset::FrameLabel>& labels) {
      count(by_category[meta.category + "/" + meta.variant], labels);
    };
    status = run_vlm_labelling(clips, {options.dataset, options.config, options.dbc, options.every, shard.index == 0},
                               read_clip_labels, labelled);
  }
  // Recorded drives have no ground truth: the agreement table is for simulated ones.
  long frames_with_truth = 0;
  for (const auto& [category, agreement] : by_category) frames_with_truth += agreement.frames;
  if (frames_with_truth > 0) print_agreement(by_category);
  return status;
}

}  // namespace

void add_label_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<LabelOptions>();
  CLI::App* command = app.add_subcommand("label", "Teacher labels on key frames into each clip's labels.csv");
  command->add_option("dataset,--dataset", options->dataset, "A dataset (splits.json), a folder of clips, or one clip")
      ->required();
  command
      ->add_option("--teacher", options->teacher,
                   "sim: the emulated teacher for simulated clips; vlm: the endpoint of --config")
      ->check(CLI::IsMember({"sim", "vlm"}))
      ->capture_default_str();
  command->add_option("--config", options->config, "A TOML file with a [vlm] section (implies --teacher vlm)")
      ->check(CLI::ExistingFile);
  command->add_option("--dbc", options->dbc, "The ego-state DBC of the clips' can.log (for the VLM's s_t and Δs)")
      ->capture_default_str();
  command->add_option("--every", options->every, "Key-frame stride")->check(CLI::Range(1, 1000))->capture_default_str();
  command->add_option("--teacher-seed", options->errors.seed, "Seed of the emulated teacher's errors")
      ->capture_default_str();
  add_shard_options(command, options->shard, options->shards, "label only this shard's clips");
  command->callback([options, &exit_code, command] {
    if (!options->config.empty() && command->count("--teacher") == 0) options->teacher = "vlm";
    if (options->teacher == "vlm" && options->config.empty()) {
      std::fprintf(stderr, "lsre label: --teacher vlm needs --config (a TOML file with a [vlm] section)\n");
      exit_code = 2;
      return;
    }
    if (options->teacher == "sim" && !options->config.empty()) {
      std::fprintf(stderr, "lsre label: --config is for --teacher vlm\n");
      exit_code = 2;
      return;
    }
    try {
      exit_code = run_label(*options);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "lsre label: %s\n", error.what());
      exit_code = 2;
    }
  });
}

}  // namespace lsre::tools

// score_recording (see recording_score.hpp).
#include "lsre/eval/recording_score.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/json_file.hpp"
#include "lsre/dataset/labels_csv.hpp"

namespace lsre::eval {
namespace {

namespace fs = std::filesystem;

struct RecordedReport {
  bool fault = false;
  bool unsafe = false;
  bool warning = false;
};

/// reports.csv as lsred's recorder writes it: frame,tick,sensor_ns,stamp_ns,state,early_warning,...
std::vector<RecordedReport> read_reports(const fs::path& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error(path.string() + ": missing (every recording has its reports)");
  std::string line;
  std::getline(file, line);
  if (line.rfind("frame,tick,sensor_ns,stamp_ns,state,early_warning,", 0) != 0) {
    throw std::runtime_error(path.string() + ":1: not the header lsred writes");
  }
  std::vector<RecordedReport> reports;
  for (std::size_t number = 2; std::getline(file, line); ++number) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
    if (fields.size() < 6 || fields[0] != std::to_string(reports.size())) {
      throw std::runtime_error(path.string() + ":" + std::to_string(number) + ": not frame " +
                               std::to_string(reports.size()) + "'s report");
    }
    const std::string& state = fields[4];
    if (state != "SAFE" && state != "CAUTION" && state != "UNSAFE" && state != "FAULT") {
      throw std::runtime_error(path.string() + ":" + std::to_string(number) + ": state \"" + state + "\" unknown");
    }
    reports.push_back({state == "FAULT", state == "UNSAFE", fields[5] == "1"});
  }
  return reports;
}

std::string percent(int part, int whole) {
  if (whole == 0) return "—";
  char text[16];
  std::snprintf(text, sizeof text, "%.1f %%", 100.0 * part / whole);
  return text;
}

}  // namespace

RecordingScore score_recording(const std::string& folder) {
  const dataset::ClipMeta meta = dataset::load_clip_meta(folder);
  if (meta.source != "lsred") {
    throw std::runtime_error(folder + "/meta.json: source is \"" + meta.source + "\", not one of lsred's recordings");
  }
  RecordingScore score;
  score.name = fs::path(folder).filename().string();
  const nlohmann::json json = dataset::read_json_file((fs::path(folder) / "meta.json").string(), "");
  std::vector<std::string> kinds;
  if (json.contains("recording") && json["recording"].contains("triggers")) {
    for (const nlohmann::json& trigger : json["recording"]["triggers"]) {
      const std::string names = trigger.value("triggers", "");
      if (std::find(kinds.begin(), kinds.end(), names) == kinds.end()) kinds.push_back(names);
    }
  }
  for (const std::string& kind : kinds) score.triggers += (score.triggers.empty() ? "" : ",") + kind;
  const std::vector<RecordedReport> reports = read_reports(fs::path(folder) / "reports.csv");
  if (static_cast<int>(reports.size()) != meta.frames) {
    throw std::runtime_error(folder + "/reports.csv: " + std::to_string(reports.size()) +
                             " reports, but meta.json has " + std::to_string(meta.frames) + " frames");
  }
  score.frames = meta.frames;
  std::vector<dataset::FrameLabel> labels;
  const fs::path labels_path = fs::path(folder) / "labels.csv";
  if (fs::exists(labels_path)) labels = dataset::read_labels_csv(labels_path.string());
  if (!labels.empty() && static_cast<int>(labels.size()) != meta.frames) {
    throw std::runtime_error(labels_path.string() + ": " + std::to_string(labels.size()) + " rows, but meta.json has " +
                             std::to_string(meta.frames) + " frames");
  }
  for (std::size_t frame = 0; frame < reports.size(); ++frame) {
    const RecordedReport& report = reports[frame];
    if (report.fault) {
      ++score.fault_frames;
      continue;
    }
    score.warned += report.warning ? 1 : 0;
    if (labels.empty() || !labels[frame].teacher_unsafe) continue;
    const bool teacher_unsafe = *labels[frame].teacher_unsafe;
    ++score.labelled_frames;
    score.teacher_unsafe += teacher_unsafe ? 1 : 0;
    score.agree += report.unsafe == teacher_unsafe ? 1 : 0;
    score.missed += teacher_unsafe && !report.unsafe ? 1 : 0;
    score.extra += !teacher_unsafe && report.unsafe ? 1 : 0;
  }
  return score;
}

std::string recordings_markdown(const std::vector<RecordingScore>& scores) {
  std::string text =
      "# lsred's recordings against the teacher\n\n"
      "What the monitor said on the vehicle (each recording's reports.csv) against the teacher's labels "
      "(labels.csv, from `lsre label --config`), on the frames that were not FAULT. A recording has no ground "
      "truth: accuracy, recall, event detection, lead and false alarms are not scored here; they need "
      "simulated or annotated clips (`lsre eval --dataset`).\n\n"
      "| recording | triggers | frames | FAULT | labelled | agreement | teacher unsafe | missed | extra | warned |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  RecordingScore total;
  total.name = "all";
  char row[512];
  const auto add_row = [&](const RecordingScore& s) {
    std::snprintf(row, sizeof row, "| %s | %s | %d | %d | %d | %s | %d | %d | %d | %d |\n", s.name.c_str(),
                  s.triggers.c_str(), s.frames, s.fault_frames, s.labelled_frames,
                  percent(s.agree, s.labelled_frames).c_str(), s.teacher_unsafe, s.missed, s.extra, s.warned);
    text += row;
  };
  for (const RecordingScore& s : scores) {
    add_row(s);
    total.frames += s.frames;
    total.fault_frames += s.fault_frames;
    total.labelled_frames += s.labelled_frames;
    total.agree += s.agree;
    total.teacher_unsafe += s.teacher_unsafe;
    total.missed += s.missed;
    total.extra += s.extra;
    total.warned += s.warned;
  }
  add_row(total);
  if (total.labelled_frames == 0) text += "\nNo recording is labelled yet: run `lsre label --config vlm.toml SPOOL`.\n";
  return text;
}

std::string recordings_json(const std::vector<RecordingScore>& scores) {
  nlohmann::json json = {{"ground_truth", false},
                         {"not_scored", {"accuracy", "recall", "event recall", "lead", "false alarms"}},
                         {"recordings", nlohmann::json::array()}};
  for (const RecordingScore& s : scores) {
    json["recordings"].push_back({{"name", s.name},
                                  {"triggers", s.triggers},
                                  {"frames", s.frames},
                                  {"fault_frames", s.fault_frames},
                                  {"labelled_frames", s.labelled_frames},
                                  {"agree", s.agree},
                                  {"teacher_unsafe", s.teacher_unsafe},
                                  {"missed", s.missed},
                                  {"extra", s.extra},
                                  {"warned", s.warned}});
  }
  return json.dump(2) + "\n";
}

}  // namespace lsre::eval

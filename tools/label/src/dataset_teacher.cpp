// A dataset's teacher.json (see dataset_teacher.hpp).
#include "lsre/label/dataset_teacher.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "lsre/dataset/json_file.hpp"

namespace lsre::label {

DatasetTeacher read_dataset_teacher(const std::string& dataset_folder) {
  const std::filesystem::path path = std::filesystem::path(dataset_folder) / "teacher.json";
  DatasetTeacher result;
  if (!std::filesystem::exists(path)) return result;
  const nlohmann::json json = dataset::read_json_file(path.string());
  const auto teacher = json.find("teacher");
  if (!json.is_object() || teacher == json.end() || !teacher->is_string() || (*teacher != "sim" && *teacher != "vlm")) {
    throw std::runtime_error(path.string() + ": \"teacher\" must be \"sim\" or \"vlm\"");
  }
  result.teacher = teacher->get<std::string>();
  const auto every = json.find("every");
  if (every == json.end() || !every->is_number_integer() || every->get<long long>() < 1 ||
      every->get<long long>() > 1000) {
    throw std::runtime_error(path.string() + ": \"every\" must be a whole number of frames from 1 to 1000");
  }
  result.every = every->get<int>();
  if (result.teacher == "sim") {
    const auto errors = json.find("errors");
    if (errors == json.end())
      throw std::runtime_error(path.string() + ": the emulated teacher's \"errors\" are missing");
    result.errors = EmulatedTeacherErrors::from_json(*errors, path.string() + ": errors");
  }
  return result;
}

void write_emulated_teacher_json(const std::string& dataset_folder, int every, const EmulatedTeacherErrors& errors) {
  const std::filesystem::path path = std::filesystem::path(dataset_folder) / "teacher.json";
  const nlohmann::json json = {{"teacher", "sim"}, {"every", every}, {"errors", errors.to_json()}};
  std::ofstream file(path);
  file << json.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace lsre::label

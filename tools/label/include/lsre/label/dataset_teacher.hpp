// A dataset's teacher.json: which teacher labelled its clips, at what
// key-frame stride and, for the emulated teacher, with which error model.
// `lsre label` writes it; `lsre eval` reads it so that its VLM-Only baseline
// asks the very teacher whose answers the model was trained on.
#pragma once

#include <optional>
#include <string>

#include "lsre/label/emulated_teacher.hpp"

namespace lsre::label {

struct DatasetTeacher {
  std::string teacher;                          ///< "sim", "vlm", or empty: the dataset has no teacher.json
  int every = 0;                                ///< the key-frame stride (0: unknown)
  std::optional<EmulatedTeacherErrors> errors;  ///< for "sim": the emulated teacher's error model
};

/// Reads `<dataset_folder>/teacher.json`; a dataset without one gives an
/// empty DatasetTeacher. Throws std::runtime_error naming the file and the
/// field when it is not JSON, names no known teacher, or its errors are bad.
[[nodiscard]] DatasetTeacher read_dataset_teacher(const std::string& dataset_folder);

/// Writes `<dataset_folder>/teacher.json` for the emulated teacher; throws on I/O errors.
void write_emulated_teacher_json(const std::string& dataset_folder, int every, const EmulatedTeacherErrors& errors);

}  // namespace lsre::label

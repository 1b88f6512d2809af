// `lsre inspect` for the project's text formats: candump logs, lsred.toml and
// the [vlm] config, a clip's meta.json and labels.csv, a dataset's
// splits.json. Each prints a summary and returns 0, or throws the reader's
// own error (ConfigError for a config, std::runtime_error for the rest),
// which names the file and the place.
#pragma once

#include <string>

namespace lsre::tools {

/// Frames, ids and time span of a candump -l log; a line that is not a frame
/// makes the log broken (printed with its number), as does a log with none.
int inspect_candump_log(const std::string& path);

/// lsred.toml, or a file with a [vlm] section for `lsre label --config`.
int inspect_config(const std::string& path);

/// A clip's meta.json, labels.csv, or a dataset's splits.json, by name.
int inspect_dataset_file(const std::string& path);

}  // namespace lsre::tools

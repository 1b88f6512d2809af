// The [vlm] section of the config `lsre label --config` reads: which
// OpenAI-compatible endpoint judges the key frames, how the frames are sent
// and how hard the client tries. The API key itself is never in the file,
// only the name of the environment variable that holds it.
#pragma once

#include <string>

namespace lsre::label {

struct VlmConfig {
  std::string base_url;     ///< e.g. "http://127.0.0.1:8000/v1"; requests go to <base_url>/chat/completions
  std::string model;        ///< the "model" field of each request
  std::string api_key_env;  ///< environment variable holding the key; empty: no Authorization header
  std::string prompt_path;  ///< the prompt template, resolved relative to the config file
  std::string cache_dir;    ///< answers on disk; empty: <dataset>/.lsre-vlm-cache
  int image_size = 512;     ///< each view is scaled so that its longer side has this many pixels
  int jpeg_quality = 90;
  double temperature = 0.0;
  int max_tokens = 300;
  double connect_timeout_s = 10.0;
  double request_timeout_s = 120.0;  ///< one HTTP attempt, from connect to the last byte
  int max_in_flight = 4;             ///< requests at once (one clip each: a clip's key frames go in order)
  int max_attempts = 6;              ///< HTTP attempts per request on 429, 5xx, timeouts and refused connections
  double backoff_initial_s = 1.0;    ///< first back-off; doubled per attempt, with jitter
  double backoff_max_s = 60.0;
};

/// Reads the [vlm] section of `path`. Throws config::ConfigError naming the
/// file, line and key of a missing, mistyped, out-of-range or unknown setting.
[[nodiscard]] VlmConfig load_vlm_config(const std::string& path);

/// The same from text; relative paths are resolved against `base_folder`.
[[nodiscard]] VlmConfig parse_vlm_config(const std::string& text, const std::string& file,
                                         const std::string& base_folder);

/// The key from the environment; empty when api_key_env is empty. Throws
/// std::runtime_error naming the variable when it is configured but unset.
[[nodiscard]] std::string api_key_from_environment(const VlmConfig& config);

}  // namespace lsre::label

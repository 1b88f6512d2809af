// Loading the [vlm] section (see vlm_config.hpp).
#include "lsre/label/vlm_config.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "lsre/config/config_error.hpp"
#include "lsre/config/toml_config_file.hpp"
#include "lsre/config/toml_table_reader.hpp"

namespace lsre::label {
namespace {

namespace fs = std::filesystem;

std::string resolved(const std::string& path, const std::string& base_folder) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(base_folder) / path).lexically_normal().string();
}

void check_url(config::TomlTableReader& vlm, const std::string& url) {
  const auto refuse = [&](const std::string& problem) {
    throw config::ConfigError(vlm.where("base_url") + ": " + problem + ", got \"" + url + "\"");
  };
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0) refuse("expected an http:// or https:// URL");
  const bool unprintable = std::any_of(url.begin(), url.end(), [](char c) {
    return static_cast<unsigned char>(c) <= ' ' || static_cast<unsigned char>(c) == 0x7F;
  });
  if (unprintable) refuse("a URL has no spaces or control characters (write a space as %20)");
  const std::size_t start = url.find("//") + 2;
  const std::size_t end = url.find('/', start);
  const std::string authority = url.substr(start, end == std::string::npos ? std::string::npos : end - start);
  // Credentials in the URL would be printed and written to teacher.json.
  if (authority.find('@') != std::string::npos || url.find_first_of("?#") != std::string::npos) {
    refuse("no user, password, query or fragment in the URL; the key goes in the variable api_key_env names");
  }
  const std::size_t closing = authority.rfind(']');  // an IPv6 host: [::1]:8080
  const std::size_t colon = authority.find(':', closing == std::string::npos ? 0 : closing);
  const std::string host = authority.substr(0, colon);
  if (host.empty() || host == "[]") refuse("the URL has no host");
  if (colon != std::string::npos) {
    const std::string port = authority.substr(colon + 1);
    const bool digits = !port.empty() && port.size() <= 5 &&
                        std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits || std::stoi(port) == 0 || std::stoi(port) > 65535) refuse("the port must be 1..65535");
  }
}

}  // namespace

VlmConfig parse_vlm_config(const std::string& text, const std::string& file, const std::string& base_folder) {
  const toml::table root = config::parse_toml_config(text, file);
  config::TomlTableReader top(root, "", file);
  if (!top.has("vlm")) throw config::ConfigError(file + ": no [vlm] section");
  config::TomlTableReader vlm = top.table("vlm");
  VlmConfig config;
  config.base_url = vlm.required_string("base_url");
  check_url(vlm, config.base_url);
  while (!config.base_url.empty() && config.base_url.back() == '/') config.base_url.pop_back();
  config.model = vlm.required_string("model");
  config.api_key_env = vlm.string("api_key_env", "");
  config.prompt_path = resolved(vlm.required_string("prompt"), base_folder);
  config.cache_dir = resolved(vlm.string("cache", ""), base_folder);
  config.image_size = static_cast<int>(vlm.integer("image_size", 32, 4096, config.image_size));
  config.jpeg_quality = static_cast<int>(vlm.integer("jpeg_quality", 10, 100, config.jpeg_quality));
  config.temperature = vlm.number("temperature", 0.0, 2.0, config.temperature);
  config.max_tokens = static_cast<int>(vlm.integer("max_tokens", 16, 32768, config.max_tokens));
  config.connect_timeout_s = vlm.number("connect_timeout_s", 0.01, 600.0, config.connect_timeout_s);
  config.request_timeout_s = vlm.number("request_timeout_s", 0.01, 3600.0, config.request_timeout_s);
  config.max_in_flight = static_cast<int>(vlm.integer("max_in_flight", 1, 256, config.max_in_flight));
  config.max_attempts = static_cast<int>(vlm.integer("max_attempts", 1, 100, config.max_attempts));
  config.backoff_initial_s = vlm.number("backoff_initial_s", 0.0, 600.0, config.backoff_initial_s);
  config.backoff_max_s = vlm.number("backoff_max_s", config.backoff_initial_s, 3600.0, config.backoff_max_s);
  vlm.finish();
  top.finish();
  return config;
}

VlmConfig load_vlm_config(const std::string& path) {
  return parse_vlm_config(config::read_config_file(path), path, fs::path(path).parent_path().string());
}

std::string api_key_from_environment(const VlmConfig& config) {
  if (config.api_key_env.empty()) return {};
  const char* key = std::getenv(config.api_key_env.c_str());
  if (key == nullptr || *key == '\0') {
    throw std::runtime_error("the environment variable " + config.api_key_env +
                             " (vlm.api_key_env) is not set; export the API key there, or set api_key_env = \"\" "
                             "for a server without one");
  }
  const std::string value = key;
  // A line break in the key would end the Authorization header and start another.
  if (std::any_of(value.begin(), value.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; })) {
    throw std::runtime_error("the environment variable " + config.api_key_env + " holds control characters");
  }
  return value;
}

}  // namespace lsre::label

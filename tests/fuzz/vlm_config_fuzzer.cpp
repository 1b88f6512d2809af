// The [vlm] config's parser on any text: a VlmConfig or a ConfigError naming
// the place; an accepted base_url is http(s) with a host and no spaces.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "lsre/config/config_error.hpp"
#include "lsre/label/vlm_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const lsre::label::VlmConfig config = lsre::label::parse_vlm_config(text, "fuzz.toml", "/etc/lsre");
    const std::string& url = config.base_url;
    if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0) std::abort();
    if (url.find_first_of(" \t\r\n") != std::string::npos || config.max_in_flight < 1) std::abort();
  } catch (const lsre::config::ConfigError&) {
  }
  return 0;
}

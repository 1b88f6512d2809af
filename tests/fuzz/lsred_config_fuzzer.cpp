// lsred.toml's parser on any text: a DaemonConfig or a ConfigError naming the
// place, nothing else (no other exception, no crash, no sanitizer report).
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "lsre/config/config_error.hpp"
#include "lsre/daemon/daemon_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const lsre::daemon::DaemonConfig config = lsre::daemon::parse_daemon_config(text, "fuzz.toml");
    if (config.cameras.empty() || config.tick.budget_ns > config.tick.period_ns) std::abort();
    for (const auto& camera : config.cameras) {
      if (camera.width < 1 || camera.height < 1 || camera.source.find('\0') != std::string::npos) std::abort();
    }
  } catch (const lsre::config::ConfigError&) {
  }
  return 0;
}

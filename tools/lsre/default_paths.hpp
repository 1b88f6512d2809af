// The files lsre uses when no option names one (the reference model, the ego
// DBC, the plot script): those installed beside the binary when it runs from
// an installation (PREFIX/bin/lsre and PREFIX/share/lsre/...), the source
// tree's when it runs from a build folder.
#pragma once

#include <string>

namespace lsre::tools {

/// `PREFIX/share/lsre/<installed>` when lsre runs as PREFIX/bin/lsre and that
/// file exists; otherwise `source` (the source tree's file, for a build folder).
std::string default_path(const char* installed, const char* source);

/// The reference model, config/ego.dbc and tools/eval/plot_risk.py.
inline std::string default_model() {
  return default_path("models/lsre-v1.safetensors", LSRE_MODELS_DIR "/lsre-v1.safetensors");
}
inline std::string default_ego_dbc() { return default_path("dbc/ego.dbc", LSRE_CONFIG_DIR "/ego.dbc"); }
inline std::string default_plot_script() {
  return default_path("eval/plot_risk.py", LSRE_TOOLS_DIR "/eval/plot_risk.py");
}

}  // namespace lsre::tools

// Choosing the engine (see engine_choice.hpp).
#include "lsre/daemon/engine_choice.hpp"

#include "lsre/config/config_error.hpp"

#if LSRE_DAEMON_WITH_CUDA
#include "lsre/models/cuda_engine.hpp"
#endif

namespace lsre::daemon {

EngineChoice choose_engine(const std::string& setting, const models::Model& model, int batch,
                           const std::string& where) {
  if (setting == "cpu") return {};
#if LSRE_DAEMON_WITH_CUDA
  const std::optional<std::string> problem = models::cuda_device_problem();
  if (!problem) {
    try {
      return {std::make_shared<models::CudaEngine>(model, batch, model.metadata.horizon), ""};
    } catch (const models::CudaError& error) {
      if (setting == "cuda") throw config::ConfigError(where + ": model.engine = \"cuda\": " + error.what());
      return {nullptr, std::string("engine auto: the CUDA engine failed (") + error.what() + "), using the CPU engine"};
    }
  }
  if (setting == "cuda") throw config::ConfigError(where + ": model.engine = \"cuda\": " + *problem);
  return {nullptr, "engine auto: " + *problem + ", using the CPU engine"};
#else
  (void)model;
  (void)batch;
  if (setting == "cuda") {
    throw config::ConfigError(where + ": model.engine = \"cuda\": this build has no CUDA engine; use \"cpu\" or \"auto\"");
  }
  return {nullptr, "engine auto: this build has no CUDA engine, using the CPU engine"};
#endif
}

}  // namespace lsre::daemon

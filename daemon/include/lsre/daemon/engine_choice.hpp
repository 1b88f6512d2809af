// Which engine runs the model (lsred.toml's model.engine): "cpu", "cuda", or
// "auto", which takes the CUDA engine when this build has it and a GPU is
// usable, and otherwise the CPU engine, saying why once.
#pragma once

#include <memory>
#include <string>

#include "lsre/models/model_file.hpp"
#include "lsre/models/step_accelerator.hpp"

namespace lsre::daemon {

struct EngineChoice {
  std::shared_ptr<models::StepAccelerator> accelerator;  ///< null: the CPU engine
  std::string note;                                      ///< why auto chose the CPU engine; empty otherwise
};

/// `setting` is model.engine; `batch` is 1 + the counterfactual plans. Throws
/// ConfigError naming `where` when "cuda" cannot be had (no CUDA in this
/// build, no usable GPU, or a CUDA call failed while loading the model).
[[nodiscard]] EngineChoice choose_engine(const std::string& setting, const models::Model& model, int batch,
                                         const std::string& where);

}  // namespace lsre::daemon

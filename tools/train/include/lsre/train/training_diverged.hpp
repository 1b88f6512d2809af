// TrainingDiverged: a loss turned NaN or infinite; the message names the stage,
// the step and the loss, and training stops there rather than export garbage.
#pragma once

#include <stdexcept>

namespace lsre::train {

class TrainingDiverged : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lsre::train

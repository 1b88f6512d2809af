// ModelFileError: the one error type of model loading. Its message names the
// file, the tensor or metadata key, and the problem, so a user can act on it.
#pragma once

#include <stdexcept>

namespace lsre::models {

class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lsre::models

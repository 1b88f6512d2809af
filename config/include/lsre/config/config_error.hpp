// ConfigError: a setting that stops start-up, with where it is
// ("lsred.toml:12:9: tick.budget_ms: must be in 1..100, got 250").
#pragma once

#include <stdexcept>
#include <string>

namespace lsre::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lsre::config

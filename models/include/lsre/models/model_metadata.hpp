// ModelMetadata: everything in a model file besides the weights (DESIGN.md
// section 5): architecture, input normalisation, rollout horizon and discount,
// classifier margin, hysteresis thresholds and the signal they watch, and
// where the model came from. Stored as one JSON string in the safetensors
// header's __metadata__ under the key "lsre".
#pragma once

#include <string>
#include <vector>

#include "lsre/models/architecture.hpp"
#include "lsre/models/model_file_error.hpp"

namespace lsre::models {

/// Which signal the hysteresis watches: V_t (the rollout value) or g_t (the margin).
enum class HysteresisSignal { value, margin };

struct Normalisation {
  std::vector<float> ego_mean, ego_std;        ///< per ego_dim
  std::vector<float> action_mean, action_std;  ///< per action_dim
};

struct ModelMetadata {
  std::string name = "lsre-v1";
  ModelArchitecture architecture;
  Normalisation normalisation;
  int horizon = 50;     ///< K, prior rollout steps
  float gamma = 0.97F;  ///< discount of the rollout value
  float margin = 1.0F;  ///< delta of the hinge loss; also the scale of the risk value
  HysteresisSignal signal = HysteresisSignal::value;
  float theta_low = -0.1F;  ///< turn unsafe at or below
  float theta_high = 0.1F;  ///< turn safe again at or above
  std::string data_hash;
  std::string source_revision;

  /// Default normalisation (mean 0, std 1) sized for the architecture.
  static ModelMetadata with_identity_normalisation(const ModelArchitecture& architecture);
};

/// The "lsre" metadata string for a model file.
std::string metadata_to_json(const ModelMetadata& metadata);

/// Parses and checks a metadata string; throws ModelFileError naming the key
/// ("metadata: rollout.gamma must be in (0, 1], got 1.5").
ModelMetadata metadata_from_json(const std::string& text);

}  // namespace lsre::models

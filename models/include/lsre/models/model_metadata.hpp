// ModelMetadata: everything in a model file besides the weights (docs/architecture.md
// section 5): architecture, the camera rig it was trained for, input
// normalisation, rollout horizon and discount, classifier margin, the two
// hysteresis bands (the risk state on g_t, the early warning on V_t), and
// where the model came from. Stored as one JSON string in the safetensors
// header's __metadata__ under the key "lsre".
#pragma once

#include <string>
#include <vector>

#include "lsre/models/architecture.hpp"
#include "lsre/models/model_file_error.hpp"

namespace lsre::models {

/// A hysteresis band (paper equation 9): unsafe at or below theta_low, safe
/// again at or above theta_high.
struct HysteresisBand {
  float theta_low = -0.1F;
  float theta_high = 0.1F;
};

/// Longest state window (ticks of g_t averaged) a model may ask for.
inline constexpr int kMaxStateWindow = 16;

struct Normalisation {
  std::vector<float> ego_mean, ego_std;        ///< per ego_dim
  std::vector<float> action_mean, action_std;  ///< per action_dim

  /// (raw - mean) / std, for ego_mean.size() values.
  void normalise_ego(const float* raw, float* out) const noexcept;
  /// (raw - mean) / std, for action_mean.size() values.
  void normalise_action(const float* raw, float* out) const noexcept;
};

struct ModelMetadata {
  std::string name = "lsre-v1";
  ModelArchitecture architecture;
  Normalisation normalisation;
  int horizon = 50;     ///< K, prior rollout steps
  float gamma = 0.97F;  ///< discount of the rollout value
  float margin = 1.0F;  ///< delta of the hinge loss; also the scale of the risk value
  /// Each view's horizontal field of view in degrees (architecture.views' order): the rig trained for.
  std::vector<float> horizontal_fov_deg;
  /// The risk state (unsafe now): g_t averaged over the last `state_window` ticks, through `state_band`.
  HysteresisBand state_band;
  int state_window = 1;
  /// The early warning (unsafe within the horizon): V_t through `warning_band`.
  HysteresisBand warning_band;
  std::string data_hash;
  std::string source_revision;

  /// Default normalisation (mean 0, std 1) and a 90-degree rig sized for the architecture.
  static ModelMetadata with_identity_normalisation(const ModelArchitecture& architecture);
};

/// The "lsre" metadata string for a model file.
std::string metadata_to_json(const ModelMetadata& metadata);

/// Parses and checks a metadata string; throws ModelFileError naming the key
/// ("metadata: rollout.gamma must be in (0, 1], got 1.5").
ModelMetadata metadata_from_json(const std::string& text);

}  // namespace lsre::models

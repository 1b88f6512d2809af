// ModelMetadata's JSON form (see model_metadata.hpp). Every key is required,
// so a file written by another version fails loudly instead of loading with
// guessed values.
#include "lsre/models/model_metadata.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

namespace lsre::models {
namespace {

using nlohmann::json;

// 2: the rig, and two bands (state, warning) for one; 3: architecture.state_classifier.
// Version 2 files still load: they hold one classifier, so nothing is guessed.
constexpr int kFormatVersion = 3;
constexpr int kOneClassifierVersion = 2;

[[noreturn]] void fail(const std::string& key, const std::string& problem) {
  throw ModelFileError("metadata: " + key + " " + problem);
}

const json& member(const json& object, const std::string& parent, const std::string& key) {
  const std::string path = parent.empty() ? key : parent + "." + key;
  if (!object.is_object()) fail(parent, "must be an object");
  const auto found = object.find(key);
  if (found == object.end()) fail(path, "is missing");
  return *found;
}

/// A JSON value as T, refused when it does not fit: an integer beyond int, or
/// a number that is not finite once it is a float (1e39 would become inf).
/// `in_list` only changes the wording of the error.
template <typename T>
T checked(const json& node, const std::string& path, bool in_list) {
  auto must = [&](const char* one, const char* many) {
    fail(path, std::string(in_list ? "must hold " : "must be ") + (in_list ? many : one));
  };
  if constexpr (std::is_same_v<T, std::string>) {
    if (!node.is_string()) must("a string", "strings");
    return node.get<std::string>();
  } else if constexpr (std::is_same_v<T, int>) {
    if (!node.is_number_integer()) must("an integer", "integers");
    const bool too_large = node.is_number_unsigned() ? node.get<std::uint64_t>() > std::numeric_limits<int>::max()
                                                     : node.get<std::int64_t>() > std::numeric_limits<int>::max();
    if (too_large || node.get<std::int64_t>() < std::numeric_limits<int>::min()) {
      fail(path, "is out of range for an integer: " + node.dump());
    }
    return static_cast<int>(node.get<std::int64_t>());
  } else {
    if (!node.is_number()) must("a number", "numbers");
    const auto value = node.get<float>();
    if (!std::isfinite(value)) fail(path, "must be finite as a float32, got " + node.dump());
    return value;
  }
}

template <typename T>
T value_of(const json& object, const std::string& parent, const std::string& key) {
  const json& node = member(object, parent, key);
  return checked<T>(node, parent.empty() ? key : parent + "." + key, false);
}

template <typename T>
std::vector<T> list_of(const json& object, const std::string& parent, const std::string& key, std::size_t size) {
  const json& node = member(object, parent, key);
  const std::string path = parent + "." + key;
  if (!node.is_array()) fail(path, "must be a list");
  if (size != 0 && node.size() != size) {
    fail(path, "must have " + std::to_string(size) + " entries, has " + std::to_string(node.size()));
  }
  std::vector<T> values;
  for (const json& entry : node) values.push_back(checked<T>(entry, path, true));
  return values;
}

ModelArchitecture architecture_from(const json& node, int version) {
  const std::string at = "architecture";
  ModelArchitecture a;
  a.views = list_of<std::string>(node, at, "views", 0);
  a.image_size = value_of<int>(node, at, "image_size");
  a.channels = list_of<int>(node, at, "channels", 0);
  a.kernel = value_of<int>(node, at, "kernel");
  a.stride = value_of<int>(node, at, "stride");
  a.ego_dim = value_of<int>(node, at, "ego_dim");
  a.action_dim = value_of<int>(node, at, "action_dim");
  a.embed = value_of<int>(node, at, "embed");
  a.deter = value_of<int>(node, at, "deter");
  a.stoch = value_of<int>(node, at, "stoch");
  a.hidden = value_of<int>(node, at, "hidden");
  a.classifier_hidden = list_of<int>(node, at, "classifier_hidden", 0);
  if (version > kOneClassifierVersion) {
    const json& state_classifier = member(node, at, "state_classifier");
    if (!state_classifier.is_boolean()) fail(at + ".state_classifier", "must be true or false");
    a.state_classifier = state_classifier.get<bool>();
  }
  if (const std::string problem = a.problem(); !problem.empty()) fail(at, "is not a valid model: " + problem);
  return a;
}

HysteresisBand band_from(const json& node, const std::string& at) {
  const HysteresisBand band{value_of<float>(node, at, "theta_low"), value_of<float>(node, at, "theta_high")};
  if (!(band.theta_low < band.theta_high)) {
    fail(at, "needs theta_low < theta_high, got " + std::to_string(band.theta_low) + " and " +
                 std::to_string(band.theta_high));
  }
  return band;
}

void check_std(const std::vector<float>& values, const std::string& key) {
  for (float value : values) {
    if (!(value > 0.0F)) fail("normalisation." + key, "must be positive, got " + std::to_string(value));
  }
}

}  // namespace

ModelMetadata ModelMetadata::with_identity_normalisation(const ModelArchitecture& architecture) {
  ModelMetadata metadata;
  metadata.architecture = architecture;
  const auto ego = static_cast<std::size_t>(architecture.ego_dim);
  const auto action = static_cast<std::size_t>(architecture.action_dim);
  metadata.normalisation = {std::vector<float>(ego, 0.0F), std::vector<float>(ego, 1.0F),
                            std::vector<float>(action, 0.0F), std::vector<float>(action, 1.0F)};
  metadata.horizontal_fov_deg.assign(architecture.views.size(), 90.0F);
  return metadata;
}

std::string metadata_to_json(const ModelMetadata& m) {
  const ModelArchitecture& a = m.architecture;
  const json document = {{"format", "lsre-model"},
                         {"version", kFormatVersion},
                         {"name", m.name},
                         {"architecture",
                          {{"views", a.views},
                           {"image_size", a.image_size},
                           {"channels", a.channels},
                           {"kernel", a.kernel},
                           {"stride", a.stride},
                           {"ego_dim", a.ego_dim},
                           {"action_dim", a.action_dim},
                           {"embed", a.embed},
                           {"deter", a.deter},
                           {"stoch", a.stoch},
                           {"hidden", a.hidden},
                           {"classifier_hidden", a.classifier_hidden},
                           {"state_classifier", a.state_classifier}}},
                         {"normalisation",
                          {{"ego_mean", m.normalisation.ego_mean},
                           {"ego_std", m.normalisation.ego_std},
                           {"action_mean", m.normalisation.action_mean},
                           {"action_std", m.normalisation.action_std}}},
                         {"rollout", {{"horizon", m.horizon}, {"gamma", m.gamma}}},
                         {"classifier", {{"margin", m.margin}}},
                         {"rig", {{"horizontal_fov_deg", m.horizontal_fov_deg}}},
                         {"hysteresis",
                          {{"state",
                            {{"theta_low", m.state_band.theta_low},
                             {"theta_high", m.state_band.theta_high},
                             {"window", m.state_window}}},
                           {"warning",
                            {{"theta_low", m.warning_band.theta_low}, {"theta_high", m.warning_band.theta_high}}}}},
                         {"provenance", {{"data_hash", m.data_hash}, {"source_revision", m.source_revision}}}};
  return document.dump();
}

ModelMetadata metadata_from_json(const std::string& text) {
  json document;
  try {
    document = json::parse(text);
  } catch (const json::exception& error) {  // parse errors, and numbers beyond a double (out_of_range)
    throw ModelFileError(std::string("metadata: not valid JSON: ") + error.what());
  }
  if (!document.is_object()) fail("(top level)", "must be an object");
  if (value_of<std::string>(document, "", "format") != "lsre-model") fail("format", "must be \"lsre-model\"");
  const int version = value_of<int>(document, "", "version");
  if (version != kFormatVersion && version != kOneClassifierVersion) {
    fail("version", "is " + std::to_string(version) + "; this build reads versions " +
                        std::to_string(kOneClassifierVersion) + " and " + std::to_string(kFormatVersion));
  }
  ModelMetadata m;
  m.name = value_of<std::string>(document, "", "name");
  m.architecture = architecture_from(member(document, "", "architecture"), version);
  const auto ego = static_cast<std::size_t>(m.architecture.ego_dim);
  const auto action = static_cast<std::size_t>(m.architecture.action_dim);
  const json& normalisation = member(document, "", "normalisation");
  m.normalisation.ego_mean = list_of<float>(normalisation, "normalisation", "ego_mean", ego);
  m.normalisation.ego_std = list_of<float>(normalisation, "normalisation", "ego_std", ego);
  m.normalisation.action_mean = list_of<float>(normalisation, "normalisation", "action_mean", action);
  m.normalisation.action_std = list_of<float>(normalisation, "normalisation", "action_std", action);
  check_std(m.normalisation.ego_std, "ego_std");
  check_std(m.normalisation.action_std, "action_std");

  const json& rollout = member(document, "", "rollout");
  m.horizon = value_of<int>(rollout, "rollout", "horizon");
  if (m.horizon < 0 || m.horizon > 1000)
    fail("rollout.horizon", "must be in 0..1000, got " + std::to_string(m.horizon));
  m.gamma = value_of<float>(rollout, "rollout", "gamma");
  if (!(m.gamma > 0.0F && m.gamma <= 1.0F)) fail("rollout.gamma", "must be in (0, 1], got " + std::to_string(m.gamma));
  m.margin = value_of<float>(member(document, "", "classifier"), "classifier", "margin");
  if (!(m.margin > 0.0F)) fail("classifier.margin", "must be positive, got " + std::to_string(m.margin));

  const json& rig = member(document, "", "rig");
  m.horizontal_fov_deg = list_of<float>(rig, "rig", "horizontal_fov_deg", m.architecture.views.size());
  for (const float fov : m.horizontal_fov_deg) {
    if (!(fov > 0.0F && fov < 180.0F)) fail("rig.horizontal_fov_deg", "must hold angles in (0, 180) degrees");
  }
  const json& hysteresis = member(document, "", "hysteresis");
  m.state_band = band_from(member(hysteresis, "hysteresis", "state"), "hysteresis.state");
  m.state_window = value_of<int>(member(hysteresis, "hysteresis", "state"), "hysteresis.state", "window");
  if (m.state_window < 1 || m.state_window > kMaxStateWindow) {
    fail("hysteresis.state.window",
         "must be in 1.." + std::to_string(kMaxStateWindow) + " ticks, got " + std::to_string(m.state_window));
  }
  m.warning_band = band_from(member(hysteresis, "hysteresis", "warning"), "hysteresis.warning");
  const json& provenance = member(document, "", "provenance");
  m.data_hash = value_of<std::string>(provenance, "provenance", "data_hash");
  m.source_revision = value_of<std::string>(provenance, "provenance", "source_revision");
  return m;
}

void Normalisation::normalise_ego(const float* raw, float* out) const noexcept {
  for (std::size_t i = 0; i < ego_mean.size(); ++i) out[i] = (raw[i] - ego_mean[i]) / ego_std[i];
}

void Normalisation::normalise_action(const float* raw, float* out) const noexcept {
  for (std::size_t i = 0; i < action_mean.size(); ++i) out[i] = (raw[i] - action_mean[i]) / action_std[i];
}

}  // namespace lsre::models

// Answers on disk, keyed by the SHA-256 of the request body: a rerun (or a
// resumed run) sends nothing that was already answered, and any change to the
// prompt, the images, the facts or the model's settings makes a new key.
// Only answers that passed validation are stored, so a failure is asked again.
#pragma once

#include <optional>
#include <string>

namespace lsre::label {

class AnswerCache {
 public:
  /// Creates `folder` when it does not exist.
  explicit AnswerCache(std::string folder);

  [[nodiscard]] static std::string key_of(const std::string& request_body);

  /// The stored response body for `key`.
  [[nodiscard]] std::optional<std::string> find(const std::string& key) const;

  /// Stores `response_body` (through a temporary file and a rename, so that a
  /// stopped run never leaves half an answer). Throws naming the file on failure.
  void store(const std::string& key, const std::string& response_body) const;

 private:
  [[nodiscard]] std::string path_of(const std::string& key) const;

  std::string folder_;
};

}  // namespace lsre::label

// StableHash: FNV-1a over bytes, the same on every platform and run (std::hash
// is neither), for cache keys and the model file's data_hash.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace lsre::dataset {

class StableHash {
 public:
  void add(const std::string& text) noexcept {
    add_bytes(text.data(), text.size());
    add_bytes("\0", 1);  // "ab" + "c" differs from "a" + "bc"
  }
  void add(std::uint64_t value) noexcept { add_bytes(&value, sizeof(value)); }
  [[nodiscard]] std::uint64_t value() const noexcept { return hash_; }
  [[nodiscard]] std::string hex() const {
    char text[17];
    std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(hash_));
    return text;
  }

 private:
  void add_bytes(const void* data, std::size_t size) noexcept {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) hash_ = (hash_ ^ bytes[i]) * 1099511628211ULL;
  }
  std::uint64_t hash_ = 1469598103934665603ULL;
};

}  // namespace lsre::dataset

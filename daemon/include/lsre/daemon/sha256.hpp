// SHA-256 (FIPS 180-4) of a file, for the model file check of lsred.toml's
// model.sha256. Written here from the standard, so lsre needs no crypto
// library for one checksum at start-up.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace lsre::daemon {

class Sha256 {
 public:
  Sha256() noexcept;
  void update(std::span<const std::uint8_t> bytes) noexcept;
  /// The digest; the object must not be updated afterwards.
  [[nodiscard]] std::array<std::uint8_t, 32> finish() noexcept;

 private:
  void compress(const std::uint8_t* block) noexcept;

  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> block_{};
  std::size_t block_size_ = 0;
  std::uint64_t total_bytes_ = 0;
};

/// Lower-case hex of the SHA-256 of `bytes`.
[[nodiscard]] std::string sha256_hex(std::span<const std::uint8_t> bytes);

/// Lower-case hex of the SHA-256 of the file at `path`; throws std::runtime_error naming it when unreadable.
[[nodiscard]] std::string sha256_of_file(const std::string& path);

}  // namespace lsre::daemon

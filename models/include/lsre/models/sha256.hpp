// SHA-256 of bytes or of a file, for lsred.toml's model.sha256 check and the
// model id lsred reports; computed by OpenSSL's libcrypto.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace lsre::models {

/// Lower-case hex of the SHA-256 of `bytes`.
[[nodiscard]] std::string sha256_hex(std::span<const std::uint8_t> bytes);

/// Lower-case hex of the SHA-256 of the file at `path`; throws std::runtime_error naming it when unreadable.
[[nodiscard]] std::string sha256_of_file(const std::string& path);

}  // namespace lsre::models

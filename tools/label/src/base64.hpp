// Base64 (RFC 4648, with padding) for the images of a request's data URLs.
// Private to tools/label.
#pragma once

#include <string>
#include <string_view>

namespace lsre::label {

[[nodiscard]] std::string base64(std::string_view bytes);

}  // namespace lsre::label

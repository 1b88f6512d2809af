// lsre's default files (see default_paths.hpp).
#include "default_paths.hpp"

#include <filesystem>
#include <system_error>

namespace lsre::tools {

std::string default_path(const char* installed, const char* source) {
  std::error_code error;
  const std::filesystem::path binary = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::filesystem::path candidate = binary.parent_path().parent_path() / "share" / "lsre" / installed;
    if (std::filesystem::exists(candidate, error)) return candidate.string();
  }
  return source;
}

}  // namespace lsre::tools

// The answer cache (see answer_cache.hpp).
#include "lsre/label/answer_cache.hpp"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "lsre/models/sha256.hpp"

namespace lsre::label {
namespace {

namespace fs = std::filesystem;

}  // namespace

AnswerCache::AnswerCache(std::string folder) : folder_(std::move(folder)) {
  std::error_code error;
  fs::create_directories(folder_, error);
  if (error) throw std::runtime_error(folder_ + ": cannot create the answer cache: " + error.message());
}

std::string AnswerCache::key_of(const std::string& request_body) {
  return models::sha256_hex({reinterpret_cast<const std::uint8_t*>(request_body.data()), request_body.size()});
}

std::string AnswerCache::path_of(const std::string& key) const {
  // Two-character folders keep any one folder small on a fleet's worth of key frames.
  return (fs::path(folder_) / key.substr(0, 2) / (key + ".json")).string();
}

std::optional<std::string> AnswerCache::find(const std::string& key) const {
  std::ifstream file(path_of(key), std::ios::binary);
  if (!file) return std::nullopt;
  std::stringstream body;
  body << file.rdbuf();
  return body.str();
}

void AnswerCache::store(const std::string& key, const std::string& response_body) const {
  static std::atomic<unsigned> counter{0};
  const std::string path = path_of(key);
  fs::create_directories(fs::path(path).parent_path());
  // Shards on several machines may share the cache over a network file system:
  // the host, the process and a counter make every writer's temporary its own,
  // and the rename makes a whole answer appear at once (the last writer of a
  // key wins; every writer of a key stores an answer to the same request).
  char host[256] = "host";
  (void)::gethostname(host, sizeof(host) - 1);
  const std::string temporary = path + ".partial." + host + "." + std::to_string(::getpid()) + "." +
                                std::to_string(counter++);
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    file << response_body;
    file.close();
    if (!file) {
      fs::remove(temporary);
      throw std::runtime_error(temporary + ": cannot write the cached answer");
    }
  }
  fs::rename(temporary, path);
}

}  // namespace lsre::label

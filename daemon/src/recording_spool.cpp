// RecordingSpool (see recording_spool.hpp).
#include "lsre/daemon/recording_spool.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "lsre/daemon/recording_triggers.hpp"

namespace lsre::daemon {
namespace {

namespace fs = std::filesystem;

std::uint64_t folder_bytes(const fs::path& folder) {
  std::uint64_t total = 0;
  std::error_code error;
  for (auto it = fs::recursive_directory_iterator(folder, error); !error && it != fs::recursive_directory_iterator();
       it.increment(error)) {
    std::error_code size_error;
    if (it->is_regular_file(size_error)) {
      const std::uintmax_t size = it->file_size(size_error);
      if (!size_error) total += size;
    }
  }
  return total;
}

bool is_partial(const fs::path& path) { return path.filename().string().rfind(RecordingSpool::kPartialPrefix, 0) == 0; }

/// Committed recordings, oldest first.
std::vector<fs::path> recordings_in(const fs::path& folder) {
  std::vector<fs::path> found;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (entry.is_directory() && !is_partial(entry.path())) found.push_back(entry.path());
  }
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace

RecordingSpool::RecordingSpool(fs::path folder, std::uint64_t limit_bytes)
    : folder_(std::move(folder)), limit_bytes_(limit_bytes) {
  std::error_code error;
  fs::create_directories(folder_, error);
  if (error) throw std::runtime_error(folder_.string() + ": cannot create the recording spool: " + error.message());
  try {
    for (const fs::directory_entry& entry : fs::directory_iterator(folder_)) {
      if (is_partial(entry.path())) fs::remove_all(entry.path());
    }
  } catch (const fs::filesystem_error& failure) {
    throw std::runtime_error(folder_.string() + ": cannot use the recording spool: " + failure.what());
  }
}

fs::path RecordingSpool::partial_path(const std::string& name) const { return folder_ / (kPartialPrefix + name); }

void RecordingSpool::commit(const std::string& name) const {
  std::error_code error;
  fs::rename(partial_path(name), folder_ / name, error);
  if (error) throw std::runtime_error((folder_ / name).string() + ": cannot rename the recording: " + error.message());
}

void RecordingSpool::abandon(const std::string& name) const noexcept {
  std::error_code error;
  fs::remove_all(partial_path(name), error);
}

SpoolTrim RecordingSpool::keep_within_limit(const std::string& newest) const {
  SpoolTrim trim;
  std::vector<fs::path> recordings = recordings_in(folder_);
  std::vector<std::uint64_t> sizes;
  std::uint64_t total = 0;
  for (const fs::path& recording : recordings) total += sizes.emplace_back(folder_bytes(recording));
  // Oldest first, the newest last whatever its name says.
  const auto newest_at = std::find(recordings.begin(), recordings.end(), folder_ / newest);
  std::size_t newest_index = recordings.size();
  if (newest_at != recordings.end()) newest_index = static_cast<std::size_t>(newest_at - recordings.begin());
  for (std::size_t i = 0; i < recordings.size() && total > limit_bytes_; ++i) {
    if (i == newest_index) continue;
    std::error_code error;
    fs::remove_all(recordings[i], error);
    if (error) continue;
    total -= sizes[i];
    ++trim.older_deleted;
  }
  if (total > limit_bytes_ && newest_index < recordings.size()) {
    std::error_code error;
    fs::remove_all(recordings[newest_index], error);
    trim.newest_deleted = !error;
  }
  return trim;
}

std::uint64_t RecordingSpool::bytes() const {
  std::uint64_t total = 0;
  for (const fs::path& recording : recordings_in(folder_)) total += folder_bytes(recording);
  return total;
}

std::string recording_name(std::int64_t stamp_ns, std::uint64_t tick, std::uint32_t triggers) {
  const std::time_t seconds = static_cast<std::time_t>(stamp_ns / 1'000'000'000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char name[96];
  const std::size_t length = std::strftime(name, sizeof name, "%Y%m%dT%H%M%S", &utc);
  std::snprintf(name + length, sizeof name - length, ".%03dZ-tick%08llu-",
                static_cast<int>((stamp_ns / 1'000'000) % 1000), static_cast<unsigned long long>(tick));
  std::string kinds = recording_trigger_names(triggers);
  std::replace(kinds.begin(), kinds.end(), ',', '+');
  return name + kinds;
}

}  // namespace lsre::daemon

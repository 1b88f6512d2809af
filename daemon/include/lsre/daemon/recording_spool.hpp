// RecordingSpool: the folder lsred's recordings go to, kept under a size
// limit. A recording is written under a temporary name (".partial-<name>")
// and renamed when complete, so a reader never sees half a clip; partial
// folders a crash left behind are removed at start-up. Names begin with the
// trigger's UTC time, so name order is age order and the oldest go first
// when the spool is over its limit.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace lsre::daemon {

struct SpoolTrim {
  std::size_t older_deleted = 0;  ///< older recordings removed to make room
  bool newest_deleted = false;    ///< the newest alone is over the limit: removed too
};

class RecordingSpool {
 public:
  /// Creates `folder` if needed and removes partial recordings in it. Throws
  /// std::runtime_error naming the folder when it cannot be created or read.
  RecordingSpool(std::filesystem::path folder, std::uint64_t limit_bytes);

  /// Where recording `name` is written before commit().
  [[nodiscard]] std::filesystem::path partial_path(const std::string& name) const;
  /// Renames the partial recording to `name`. Throws std::runtime_error.
  void commit(const std::string& name) const;
  /// Removes the partial recording, if any (after a failed write).
  void abandon(const std::string& name) const noexcept;
  /// Deletes the oldest recordings until the spool holds at most the limit;
  /// `newest` (just committed) goes last.
  SpoolTrim keep_within_limit(const std::string& newest) const;
  /// Bytes of the committed recordings.
  [[nodiscard]] std::uint64_t bytes() const;

  [[nodiscard]] const std::filesystem::path& folder() const noexcept { return folder_; }

  static constexpr const char* kPartialPrefix = ".partial-";

 private:
  std::filesystem::path folder_;
  std::uint64_t limit_bytes_;
};

/// "20261221T160412.345Z-tick00000045-unsafe": a recording's folder name.
[[nodiscard]] std::string recording_name(std::int64_t stamp_ns, std::uint64_t tick, std::uint32_t triggers);

}  // namespace lsre::daemon

// Log: lsred's messages, one line each on stderr, which systemd puts in the
// journal. Under systemd (JOURNAL_STREAM set) each line starts with the
// syslog priority in angle brackets, so `journalctl -p warning` filters
// them. Only non-real-time threads log: start-up, the publisher thread
// (state changes, health), shutdown. Thread-safe (one write per line).
#pragma once

#include <string_view>

namespace lsre::daemon {

enum class LogLevel { debug = 0, info = 1, warning = 2, error = 3 };

/// "debug", "info", "warning", "error" (the values lsred.toml accepts).
[[nodiscard]] LogLevel log_level_named(std::string_view name) noexcept;

void set_log_level(LogLevel level) noexcept;

/// Writes `message` when `level` is at or above the set level.
void log(LogLevel level, std::string_view message) noexcept;

/// Remembers where stderr goes, at start-up, for reopen_log.
void remember_log_target() noexcept;

/// Reopens the file stderr went to at start-up (SIGHUP after log rotation
/// renamed or removed it); a terminal, pipe or the journal is left alone.
void reopen_log() noexcept;

}  // namespace lsre::daemon

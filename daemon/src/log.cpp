// Log (see log.hpp).
#include "lsre/daemon/log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace lsre::daemon {
namespace {

std::atomic<LogLevel> current_level{LogLevel::info};

bool under_journal() noexcept {
  static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr;
  return journal;
}

const char* prefix(LogLevel level) noexcept {
  if (under_journal()) {  // sd-daemon.h's SD_DEBUG .. SD_ERR
    switch (level) {
      case LogLevel::debug:
        return "<7>";
      case LogLevel::info:
        return "<6>";
      case LogLevel::warning:
        return "<4>";
      case LogLevel::error:
        return "<3>";
    }
  }
  switch (level) {
    case LogLevel::debug:
      return "lsred: debug: ";
    case LogLevel::info:
      return "lsred: ";
    case LogLevel::warning:
      return "lsred: warning: ";
    case LogLevel::error:
      return "lsred: error: ";
  }
  return "";
}

}  // namespace

LogLevel log_level_named(std::string_view name) noexcept {
  if (name == "debug") return LogLevel::debug;
  if (name == "warning") return LogLevel::warning;
  if (name == "error") return LogLevel::error;
  return LogLevel::info;
}

void set_log_level(LogLevel level) noexcept { current_level.store(level, std::memory_order_relaxed); }

void log(LogLevel level, std::string_view message) noexcept {
  if (level < current_level.load(std::memory_order_relaxed)) return;
  try {
    std::string line = prefix(level);
    line.append(message);
    line.push_back('\n');
    // One write: lines from different threads do not interleave.
    [[maybe_unused]] const ssize_t written = ::write(STDERR_FILENO, line.data(), line.size());
  } catch (...) {  // out of memory: the message is lost, the caller is not
  }
}

namespace {
char log_target[4096] = {};  // set once at start-up, before any thread
}  // namespace

void remember_log_target() noexcept {
  char target[sizeof(log_target)];
  const ssize_t length = readlink("/proc/self/fd/2", target, sizeof(target) - 1);
  if (length <= 0 || target[0] != '/') return;  // a pipe or socket (the journal): nothing to reopen
  target[length] = '\0';
  if (std::string_view(target).rfind("/dev/", 0) == 0) return;  // a terminal
  std::memcpy(log_target, target, static_cast<std::size_t>(length) + 1);
}

void reopen_log() noexcept {
  if (log_target[0] == '\0') return;
  const int file = open(log_target, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0640);
  if (file < 0) return;
  dup2(file, STDERR_FILENO);
  close(file);
}

}  // namespace lsre::daemon

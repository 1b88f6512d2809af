// One candump -l line: it parses to a frame or names a problem, never
// anything else; a parsed frame has a length CAN allows, and formatting it
// and parsing it again gives the same frame.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "lsre/hal/candump_log.hpp"

namespace {
bool same(const lsre::hal::CanFrame& a, const lsre::hal::CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.error != b.error || a.fd != b.fd ||
      a.length != b.length || a.timestamp_ns / 1000 != b.timestamp_ns / 1000) {
    return false;
  }
  if (a.fd && a.fd_flags != b.fd_flags) return false;
  for (std::size_t i = 0; i < a.length && !a.remote; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  if (line.find('\n') != std::string_view::npos) return 0;  // one line at a time, as the reader splits them
  std::string problem;
  const auto record = lsre::hal::parse_candump_line(line, problem);
  if (!record) {
    if (problem.empty()) std::abort();  // a refusal always says why
    return 0;
  }
  const lsre::hal::CanFrame& frame = record->frame;
  if (frame.timestamp_ns < 0 || !lsre::hal::is_can_data_length(frame.length)) std::abort();
  if (!frame.fd && frame.length > 8) std::abort();
  std::string again_problem;
  const auto again = lsre::hal::parse_candump_line(lsre::hal::format_candump_line(*record), again_problem);
  if (!again || !same(frame, again->frame)) std::abort();
  return 0;
}

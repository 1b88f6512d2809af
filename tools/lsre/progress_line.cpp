// ProgressLine (see progress_line.hpp).
#include "progress_line.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace lsre::tools {

ProgressLine::ProgressLine(std::string label, double total, std::string unit, std::FILE* stream)
    : label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      stream_(stream),
      interactive_(isatty(fileno(stream)) != 0),
      started_(std::chrono::steady_clock::now()),
      last_plain_line_(started_) {}

void ProgressLine::update(double done, const std::string& detail) { draw(done, detail, false); }

void ProgressLine::finish(const std::string& detail) { draw(total_, detail, true); }

void ProgressLine::finish_at(double done, const std::string& detail) { draw(done, detail, true); }

void ProgressLine::draw(double done, const std::string& detail, bool final) {
  const auto now = std::chrono::steady_clock::now();
  if (!interactive_ && !final && now - last_plain_line_ < std::chrono::seconds(5)) return;
  last_plain_line_ = now;

  constexpr int kBarWidth = 24;
  const double fraction = total_ > 0 ? std::clamp(done / total_, 0.0, 1.0) : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * kBarWidth));
  const double elapsed = std::chrono::duration<double>(now - started_).count();
  const double eta = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;

  std::fprintf(stream_, "%s%s [%.*s%*s] %.1f/%.1f %s  ETA %.0f s  %s%s", interactive_ ? "\r\033[K" : "", label_.c_str(),
               filled, "========================", kBarWidth - filled, "", done, total_, unit_.c_str(), eta,
               detail.c_str(), interactive_ && !final ? "" : "\n");
  std::fflush(stream_);
}

}  // namespace lsre::tools

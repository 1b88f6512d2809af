// ProgressLine: one self-rewriting terminal line with a bar, counts and an ETA,
// for every long-running lsre command. On a terminal it redraws in place; in
// a log (CI) it prints a plain line at most every few seconds.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace lsre::tools {

class ProgressLine {
 public:
  ProgressLine(std::string label, double total, std::string unit, std::FILE* stream = stderr);

  /// Shows `done` of the total, with `detail` appended (for example live counters).
  void update(double done, const std::string& detail);
  /// Draws the final state and ends the line.
  void finish(const std::string& detail);
  /// The same for a run that ended after `done` (stopped early).
  void finish_at(double done, const std::string& detail);

 private:
  void draw(double done, const std::string& detail, bool final);

  std::string label_;
  double total_;
  std::string unit_;
  std::FILE* stream_;
  bool interactive_;
  std::chrono::steady_clock::time_point started_;
  std::chrono::steady_clock::time_point last_plain_line_;
};

}  // namespace lsre::tools

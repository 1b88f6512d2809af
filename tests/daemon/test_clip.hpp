// Test fixtures for the daemon: a clip folder in the format of docs/architecture.md
// section 6 (cam/<view>/NNNNNN.png, can.log encoded with config/ego.dbc), a
// random model file, and an lsred.toml that replays them. Real files; only
// the content is made up. (The simulator issue makes real scenario clips.)
#pragma once

#include <cstdint>
#include <string>

namespace lsre::test {

struct TestClipOptions {
  int frames = 20;
  int side = 64;               ///< images are side x side
  int frozen_from = -1;        ///< from this frame on, the front image stops changing (-1: never)
  int front_frames = -1;       ///< the front camera has only this many frames (-1: all)
  double can_seconds = -1.0;   ///< the CAN log covers only this long (-1: the whole clip)
  double can_gap_from = -1.0;  ///< no CAN frames from this time ...
  double can_gap_to = -1.0;    ///< ... to this one (seconds; -1: no gap)
  double fps = 10.0;
  int black_from = -1;                    ///< from this frame on, the front image is black (-1: never)
  int small_front_frame = -1;             ///< this front frame is a quarter of the size (-1: none)
  double speed_out_of_range_from = -1.0;  ///< from this time on, Speed is 150 m/s, beyond the DBC's [0, 100]
};

/// Writes the clip into `folder` (created). CAN frames every 20 ms from 1.7e9 s.
void write_test_clip(const std::string& folder, const TestClipOptions& options = {});

/// A random model for 64x64 views (seed fixed), saved at `path`.
void write_test_model(const std::string& path);

/// An lsred.toml at `path` that replays `clip` with `model`; `extra` is appended verbatim (more tables).
void write_test_config(const std::string& path, const std::string& clip, const std::string& model,
                       const std::string& extra = "", std::uint32_t dds_domain = 0);

/// A fresh folder under the test temp dir, unique to this process and test.
std::string fresh_test_folder(const std::string& name);

/// A DDS domain in [first, first + count) from this process and test, so
/// that tests running side by side (ctest -j) do not hear each other. Each
/// test binary uses a range of its own.
std::uint32_t test_dds_domain(std::uint32_t first, std::uint32_t count);

}  // namespace lsre::test

// CameraFrame: one RGB image with its capture time and sequence number, sized
// once at start-up (the TripleBuffer between a camera thread and the tick
// holds three of them), plus the statistics the health check needs, computed
// on the camera thread so the tick only compares numbers.
#pragma once

#include <cstdint>
#include <vector>

namespace lsre::hal {

struct CameraFrame {
  /// Allocates the pixel buffer for width x height RGB, once.
  CameraFrame(int frame_width, int frame_height)
      : width(frame_width), height(frame_height), pixels(static_cast<std::size_t>(frame_width) * frame_height * 3) {}

  int width;
  int height;
  std::vector<std::uint8_t> pixels;  ///< rows of interleaved R, G, B
  std::int64_t capture_ns = 0;       ///< 0: no frame yet
  std::uint64_t sequence = 0;
  bool wrong_size = false;         ///< the camera delivered another size; pixels are not valid
  std::uint64_t content_hash = 0;  ///< of the pixels: equal hashes on consecutive frames mean a frozen image
  float mean_level = 0.0F;         ///< mean of all channels, 0..255

  /// Computes content_hash and mean_level from the pixels (camera thread).
  void summarise() noexcept;
};

}  // namespace lsre::hal

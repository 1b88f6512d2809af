// CameraSource: what every camera is to the daemon, live or replayed. A
// CameraThread calls capture() in a loop; each frame lands in the source's
// TripleBuffer, whose reader (the tick) never blocks and never allocates.
// The three frames are sized once, at construction, to the configured size;
// a camera that delivers another size publishes frames flagged wrong_size.
#pragma once

#include <atomic>
#include <cstdint>

#include "lsre/hal/camera_frame.hpp"
#include "lsre/hal/frame_history.hpp"
#include "lsre/rt/triple_buffer.hpp"

namespace lsre::hal {

enum class CaptureStatus : std::uint8_t {
  frame,          ///< a new frame was published
  reconnecting,   ///< the device is gone or failed; it is being reopened with back-off
  end_of_stream,  ///< a replay reached its last frame
  stopped,        ///< `stop` was set during a wait
};

/// Largest frame side a camera may be configured with.
inline constexpr int kMaxFrameSide = 8192;

/// `width` when width x height is a frame size lsre accepts (1..kMaxFrameSide
/// each); throws std::invalid_argument naming `what` otherwise.
int checked_frame_width(int width, int height, const char* what);

class CameraSource {
 public:
  /// Throws std::invalid_argument for a size outside 1..kMaxFrameSide, before allocating.
  CameraSource(int width, int height) : frames_(checked_frame_width(width, height, "camera"), height) {}
  virtual ~CameraSource() = default;
  CameraSource(const CameraSource&) = delete;
  CameraSource& operator=(const CameraSource&) = delete;

  /// Waits for the next frame and publishes it (camera thread only). A wait
  /// (pacing, back-off) ends early when `stop` is set.
  virtual CaptureStatus capture(const std::atomic<bool>& stop) = 0;

  /// The tick's side: update() then read_buffer().
  [[nodiscard]] rt::TripleBuffer<CameraFrame>& frames() noexcept { return frames_; }

  /// Every frame published from now on is also kept in `history` (lsred's
  /// recorder), by the thread that publishes it. Set before capturing starts;
  /// null: none.
  void keep_frames_in(FrameHistory* history) noexcept { history_ = history; }

 protected:
  rt::TripleBuffer<CameraFrame> frames_;
  FrameHistory* history_ = nullptr;
};

}  // namespace lsre::hal

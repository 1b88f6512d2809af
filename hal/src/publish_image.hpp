// publish_image: the one way a decoded OpenCV image becomes a CameraFrame,
// shared by the replay and the live sources: size check, BGR to RGB into the
// frame's own buffer (no allocation when the size is right), statistics for
// the health check, then publish. Private to hal/.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "lsre/hal/camera_frame.hpp"
#include "lsre/hal/frame_history.hpp"
#include "lsre/rt/triple_buffer.hpp"

namespace lsre::hal {

/// Publishes `image` (BGR, BGRA or grey, as OpenCV decodes) as the next frame.
/// An empty image, another size or another pixel format is published with
/// wrong_size set. Returns false in that case. A sound frame is also kept in
/// `history` when there is one (before it is published: the tick may name it
/// at once).
bool publish_image(const cv::Mat& image, std::int64_t capture_ns, std::uint64_t sequence,
                   rt::TripleBuffer<CameraFrame>& frames, FrameHistory* history);

}  // namespace lsre::hal

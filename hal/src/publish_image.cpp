// publish_image (see publish_image.hpp).
#include "publish_image.hpp"

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "image_decoding.hpp"
#include "lsre/hal/camera_source.hpp"

namespace lsre::hal {

int checked_frame_width(int width, int height, const char* what) {
  if (width < 1 || height < 1 || width > kMaxFrameSide || height > kMaxFrameSide) {
    throw std::invalid_argument(std::string(what) + ": frame size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside 1.." + std::to_string(kMaxFrameSide));
  }
  return width;
}

bool publish_image(const cv::Mat& image, std::int64_t capture_ns, std::uint64_t sequence,
                   rt::TripleBuffer<CameraFrame>& frames, FrameHistory* history) {
  CameraFrame& frame = frames.write_buffer();
  const int conversion = image.empty() ? -1 : conversion_to_rgb(image);
  frame.wrong_size = conversion < 0 || image.cols != frame.width || image.rows != frame.height;
  if (!frame.wrong_size) {
    cv::Mat rgb(frame.height, frame.width, CV_8UC3, frame.pixels.data());  // writes into the frame's own buffer
    cv::cvtColor(image, rgb, conversion);
  }
  frame.capture_ns = capture_ns;
  frame.sequence = sequence;
  frame.summarise();
  if (history != nullptr) history->record(frame);
  frames.publish();
  return !frame.wrong_size;
}

}  // namespace lsre::hal

// CameraThread (see camera_thread.hpp).
#include "lsre/hal/camera_thread.hpp"

#include "lsre/rt/interruptible_sleep.hpp"

namespace lsre::hal {

CameraThread::CameraThread(CameraSource& source) : source_(source), thread_([this] { run(); }) {}

CameraThread::~CameraThread() { stop(); }

void CameraThread::stop() {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) thread_.join();
}

void CameraThread::run() {
  while (!stop_.load(std::memory_order_relaxed)) {
    CaptureStatus status = CaptureStatus::stopped;
    try {
      status = source_.capture(stop_);
    } catch (...) {
      // OpenCV throws on some driver failures; the camera thread must not die
      // of it. The tick sees the camera go stale meanwhile.
      failures_.fetch_add(1, std::memory_order_relaxed);
      rt::sleep_unless_stopped(100'000'000, stop_);
    }
    if (status == CaptureStatus::end_of_stream) break;
  }
  finished_.store(true, std::memory_order_release);
}

}  // namespace lsre::hal

// CameraThread: the thread that keeps one CameraSource's TripleBuffer fresh,
// calling capture() until stopped or until a replay ends. One per camera; the
// daemon starts them before its real-time phase and stops them at shutdown.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "lsre/hal/camera_source.hpp"

namespace lsre::hal {

class CameraThread {
 public:
  /// Starts capturing from `source`, which must outlive this object.
  explicit CameraThread(CameraSource& source);
  /// Stops and joins.
  ~CameraThread();
  CameraThread(const CameraThread&) = delete;
  CameraThread& operator=(const CameraThread&) = delete;

  /// Asks the thread to stop and waits for it; a capture blocked in the device
  /// returns first (a camera delivers within a frame period).
  void stop();

  /// The source ended (a replay's last frame) and the thread has finished.
  [[nodiscard]] bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }
  /// Exceptions thrown by capture(): counted, then capture goes on after a pause.
  [[nodiscard]] std::uint64_t failures() const noexcept { return failures_.load(std::memory_order_relaxed); }

 private:
  void run();

  CameraSource& source_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  std::atomic<std::uint64_t> failures_{0};
  std::thread thread_;
};

}  // namespace lsre::hal

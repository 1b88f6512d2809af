// Recorder: lsred keeps the last seconds of what it saw and, when a trigger
// fires (recording_triggers.hpp), writes them out as a clip for the next
// round of labelling: the four views, the CAN frames and the reports, from
// `before_s` before the trigger to `after_s` after it.
//
// Who does what, so that the tick neither waits nor copies an image:
//  - each camera thread keeps its frames in a FrameHistory as it publishes
//    them (hal/);
//  - the CAN thread pushes each frame into an OverwritingRing;
//  - the tick pushes a RecorderTick (its report, its sensor time, and the
//    sequence number of each view's frame it used) into another;
//  - the recorder's own thread, at idle priority, drains both rings into
//    histories of its own, runs the triggers and, when a window has closed,
//    copies the window's frames out of the FrameHistories (by sequence
//    number) and writes the clip into the spool (recording_spool.hpp).
// Everything is allocated in the constructor. A slow or full disk makes the
// recorder fall behind: the rings overwrite, and a recording missing any of
// its frames, ticks or its space is dropped and counted, never written with
// holes. The tick is never delayed.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lsre/daemon/recording_triggers.hpp"
#include "lsre/daemon/tick_report.hpp"
#include "lsre/hal/can_frame.hpp"
#include "lsre/hal/frame_history.hpp"
#include "lsre/rt/overwriting_ring.hpp"

namespace lsre::daemon {

/// What the tick hands the recorder. Trivially copyable (it crosses a ring).
struct RecorderTick {
  TickReport report;
  std::int64_t sensor_ns = 0;                              ///< the sources' clock (CAN frames are stamped on it)
  std::array<std::uint64_t, kViewCount> frame_sequence{};  ///< 0: the view had no frame
};

struct RecorderView {
  std::string name;
  int width = 0;
  int height = 0;
  double frames_per_second = 10.0;
  double horizontal_fov_deg = 0.0;
};

struct RecorderSettings {
  std::string spool;                             ///< the folder recordings go to
  std::uint64_t spool_limit_bytes = 2ULL << 30;  ///< oldest recordings are deleted beyond it
  double before_s = 10.0;
  double after_s = 5.0;
  std::int64_t tick_period_ns = 100'000'000;
  RecordingTriggerConfig triggers;
  std::vector<RecorderView> views;  ///< the model's view order
  std::size_t can_history_frames = 16384;
  std::string model_id;
  std::string can_interface = "can0";  ///< the interface name in can.log's lines
  /// An external request (a DDS topic): true and its reason, or false. Called by the recorder's thread.
  std::function<bool(std::string& reason)> take_request;
  std::int64_t inject_write_stall_ns = 0;  ///< fault injection: each write waits this long first (a stalled disk)
};

struct RecorderCounters {
  std::atomic<std::uint64_t> written{0};
  std::atomic<std::uint64_t> dropped{0};
};

class Recorder {
 public:
  /// Allocates every history and buffer; creates the spool folder and removes
  /// partial recordings a crash left there. Throws std::runtime_error naming
  /// the spool when it cannot be used.
  explicit Recorder(RecorderSettings settings);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// The tick: wait-free, no allocation.
  void on_tick(const RecorderTick& tick) noexcept { ticks_->push(tick); }
  /// The CAN thread: wait-free, no allocation.
  void on_can_frame(const hal::CanFrame& frame) noexcept { can_frames_->push(frame); }
  /// Any thread, and signal handlers (SIGUSR1): a lock-free atomic increment.
  void request() noexcept { external_requests_.fetch_add(1, std::memory_order_relaxed); }

  /// Where camera `view` keeps its frames (CameraSource::keep_frames_in).
  [[nodiscard]] hal::FrameHistory& frame_history(std::size_t view) noexcept { return *frame_histories_[view]; }

  /// The recorder's work, once: drain, trigger, write what is complete. Its
  /// thread calls this; a lockstep replay calls it after every tick.
  void poll();
  /// At stop: writes the recording under way with the ticks it has.
  void finish();
  /// The recorder's thread: poll() until `stop`, then finish(). Lowers its
  /// own priority to SCHED_IDLE first.
  void run(const std::atomic<bool>& stop);

  [[nodiscard]] const RecorderCounters& counters() const noexcept { return counters_; }
  /// What the constructor allocated: the frame histories, the rings and the window's buffers.
  [[nodiscard]] std::size_t memory_bytes() const noexcept;

  static constexpr std::size_t kTickRingSize = 512;
  static constexpr std::size_t kCanRingSize = 8192;

 private:
  struct Window;
  struct State;

  void drain_can() noexcept;
  void on_drained_tick(const RecorderTick& tick);
  void seal_and_write();
  void drop(const std::string& name, const std::string& why);

  RecorderSettings settings_;
  std::unique_ptr<rt::OverwritingRing<RecorderTick, kTickRingSize>> ticks_;
  std::unique_ptr<rt::OverwritingRing<hal::CanFrame, kCanRingSize>> can_frames_;
  std::vector<std::unique_ptr<hal::FrameHistory>> frame_histories_;
  std::atomic<std::uint32_t> external_requests_{0};
  RecorderCounters counters_;
  std::unique_ptr<State> state_;
};

}  // namespace lsre::daemon

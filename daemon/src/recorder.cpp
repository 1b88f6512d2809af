// Recorder (see recorder.hpp).
#include "lsre/daemon/recorder.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lsre/daemon/log.hpp"
#include "lsre/daemon/recording_spool.hpp"
#include "lsre/daemon/recording_writer.hpp"
#include "lsre/rt/interruptible_sleep.hpp"
#include "lsre/rt/monotonic_clock.hpp"

namespace lsre::daemon {
namespace {

constexpr std::int64_t kPollPeriodNs = 20'000'000;
/// CAN frames kept before a recording's first frame, so that every
/// quantity's latest value precedes it (the daemon's default timeout is 200 ms).
constexpr std::int64_t kCanLeadNs = 1'000'000'000;
/// The cameras' histories hold this much more than a recording, the time the
/// recorder's thread has to copy a closed window out.
constexpr double kHistorySlackS = 5.0;

/// The newest `capacity` values pushed, oldest first by index. The recorder's
/// thread alone uses it.
template <typename T>
class NewestValues {
 public:
  explicit NewestValues(std::size_t capacity) : values_(capacity) {}
  void push(const T& value) noexcept {
    values_[(first_ + size_) % values_.size()] = value;
    if (size_ < values_.size()) {
      ++size_;
    } else {
      first_ = (first_ + 1) % values_.size();
    }
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] const T& operator[](std::size_t index) const noexcept {
    return values_[(first_ + index) % values_.size()];
  }

 private:
  std::vector<T> values_;
  std::size_t first_ = 0;
  std::size_t size_ = 0;
};

std::size_t ticks_in(double seconds, std::int64_t period_ns) {
  return static_cast<std::size_t>(std::ceil(seconds * 1e9 / static_cast<double>(period_ns) - 1e-9));
}

}  // namespace

struct Recorder::Window {
  bool open = false;
  std::uint64_t first_tick = 0;
  std::uint64_t trigger_tick = 0;
  std::uint64_t end_tick = 0;
  std::uint32_t triggers = 0;
  std::int64_t trigger_stamp_ns = 0;
};

struct Recorder::State {
  State(const RecorderSettings& settings, std::size_t window_ticks)
      : triggers(settings.triggers),
        spool(settings.spool, settings.spool_limit_bytes),
        ticks(window_ticks),
        can_frames(settings.can_history_frames) {}

  RecordingTriggers triggers;
  RecordingSpool spool;
  NewestValues<RecorderTick> ticks;
  NewestValues<hal::CanFrame> can_frames;
  std::size_t before_ticks = 0;
  std::size_t after_ticks = 0;
  Window window;
  RecordingContents contents;
  std::string pending_reason;
};

Recorder::Recorder(RecorderSettings settings)
    : settings_(std::move(settings)),
      ticks_(std::make_unique<rt::OverwritingRing<RecorderTick, kTickRingSize>>()),
      can_frames_(std::make_unique<rt::OverwritingRing<hal::CanFrame, kCanRingSize>>()) {
  if (settings_.views.empty() || settings_.views.size() > kViewCount) {
    throw std::invalid_argument("recorder: 1 to 4 views, not " + std::to_string(settings_.views.size()));
  }
  const std::size_t before = ticks_in(settings_.before_s, settings_.tick_period_ns);
  const std::size_t after = ticks_in(settings_.after_s, settings_.tick_period_ns);
  const std::size_t window_ticks = before + after + 1;
  state_ = std::make_unique<State>(settings_, window_ticks);
  state_->before_ticks = before;
  state_->after_ticks = after;
  std::size_t frame_bytes = 0;
  for (const RecorderView& view : settings_.views) {
    const auto frames = static_cast<std::size_t>(std::ceil((settings_.before_s + settings_.after_s + kHistorySlackS) *
                                                           view.frames_per_second)) +
                        2;
    frame_histories_.push_back(std::make_unique<hal::FrameHistory>(view.width, view.height, frames));
    frame_bytes += frame_histories_.back()->frame_bytes();
  }
  RecordingContents& contents = state_->contents;
  contents.ticks.reserve(window_ticks);
  contents.can_frames.reserve(settings_.can_history_frames);
  contents.pixels.resize(window_ticks * frame_bytes);
}

Recorder::~Recorder() = default;

std::size_t Recorder::memory_bytes() const noexcept {
  std::size_t bytes = sizeof(*ticks_) + sizeof(*can_frames_) + state_->contents.pixels.size() +
                      state_->contents.ticks.capacity() * sizeof(RecorderTick) * 2 +
                      state_->contents.can_frames.capacity() * sizeof(hal::CanFrame) * 2;
  for (const auto& history : frame_histories_) bytes += history->capacity() * history->frame_bytes();
  return bytes;
}

void Recorder::drain_can() noexcept {
  hal::CanFrame frame;
  while (can_frames_->try_pop(frame)) state_->can_frames.push(frame);
}

void Recorder::poll() {
  drain_can();
  std::string reason;
  if (settings_.take_request && settings_.take_request(reason)) {
    if (!state_->pending_reason.empty()) state_->pending_reason += "; ";
    state_->pending_reason += reason.empty() ? "DDS request" : reason;
  }
  RecorderTick tick;
  while (ticks_->try_pop(tick)) on_drained_tick(tick);
}

void Recorder::on_drained_tick(const RecorderTick& tick) {
  State& state = *state_;
  state.ticks.push(tick);
  const bool external = external_requests_.exchange(0, std::memory_order_relaxed) != 0 || !state.pending_reason.empty();
  const std::uint32_t fired = state.triggers.on_report(tick.report, external);
  Window& window = state.window;
  const std::uint64_t index = tick.report.tick;
  if (fired != 0) {
    if (!window.open) {
      window = {true,  index > state.before_ticks ? index - state.before_ticks : 0,
                index, index + state.after_ticks,
                0,     tick.report.stamp_ns};
      state.contents.triggers.clear();
    }
    window.triggers |= fired;
    std::string why = (fired & kTriggerExternal) != 0 ? state.pending_reason : std::string();
    if ((fired & kTriggerExternal) != 0 && why.empty()) why = "SIGUSR1";
    state.contents.triggers.push_back({index, fired, std::move(why)});
    state.pending_reason.clear();
    log(LogLevel::info, "recorder: " + recording_trigger_names(fired) + " at tick " + std::to_string(index));
  }
  if (window.open && index >= window.end_tick) seal_and_write();
}

void Recorder::drop(const std::string& name, const std::string& why) {
  counters_.dropped.fetch_add(1, std::memory_order_relaxed);
  log(LogLevel::warning, "recorder: recording " + name + " dropped: " + why);
}

void Recorder::seal_and_write() {
  State& state = *state_;
  Window& window = state.window;
  window.open = false;
  RecordingContents& contents = state.contents;
  contents.name = recording_name(window.trigger_stamp_ns, window.trigger_tick, window.triggers);
  drain_can();
  // The window's ticks, which must follow one another: a gap is ticks the ring overwrote.
  contents.ticks.clear();
  for (std::size_t i = 0; i < state.ticks.size(); ++i) {
    const RecorderTick& tick = state.ticks[i];
    if (tick.report.tick < window.first_tick || tick.report.tick > window.end_tick) continue;
    if (!contents.ticks.empty() && tick.report.tick != contents.ticks.back().report.tick + 1) {
      return drop(contents.name, "ticks " + std::to_string(contents.ticks.back().report.tick + 1) + ".." +
                                     std::to_string(tick.report.tick - 1) + " were lost (the recorder fell behind)");
    }
    contents.ticks.push_back(tick);
  }
  // Each tick's frames by sequence number. Ticks before every camera had
  // delivered are left out, and a camera without a usable frame (none, or
  // another size: sequence 0) ends the clip there; a frame gone from the
  // history means the recorder was too slow.
  std::size_t kept = 0;
  std::uint8_t* pixels = contents.pixels.data();
  for (const RecorderTick& tick : contents.ticks) {
    const auto unusable = std::find(tick.frame_sequence.begin(), tick.frame_sequence.begin() + frame_histories_.size(),
                                    std::uint64_t{0}) != tick.frame_sequence.begin() + frame_histories_.size();
    if (unusable && kept > 0) break;
    bool all = !unusable;
    std::uint8_t* at = pixels;
    for (std::size_t view = 0; view < frame_histories_.size() && all; ++view) {
      all = frame_histories_[view]->copy_out(tick.frame_sequence[view], at);
      at += frame_histories_[view]->frame_bytes();
    }
    if (!all) {
      if (kept == 0) continue;
      return drop(contents.name, "the frames of tick " + std::to_string(tick.report.tick) +
                                     " were overwritten before the recorder copied them");
    }
    contents.ticks[kept++] = tick;
    pixels = at;
  }
  contents.ticks.resize(kept);
  if (kept == 0) return drop(contents.name, "no tick in its window had a frame from every camera");
  contents.can_frames.clear();
  const std::int64_t from = contents.ticks.front().sensor_ns - kCanLeadNs;
  const std::int64_t to = contents.ticks.back().sensor_ns;
  for (std::size_t i = 0; i < state.can_frames.size(); ++i) {
    const hal::CanFrame& frame = state.can_frames[i];
    if (frame.timestamp_ns >= from && frame.timestamp_ns <= to) contents.can_frames.push_back(frame);
  }
  try {
    if (settings_.inject_write_stall_ns > 0)
      rt::sleep_until_ns(rt::monotonic_now_ns() + settings_.inject_write_stall_ns);
    write_recording(contents, settings_, state.spool.partial_path(contents.name));
    state.spool.commit(contents.name);
  } catch (const std::exception& failure) {
    state.spool.abandon(contents.name);
    return drop(contents.name, failure.what());
  }
  const SpoolTrim trim = state.spool.keep_within_limit(contents.name);
  if (trim.older_deleted > 0) {
    log(LogLevel::info, "recorder: deleted the " + std::to_string(trim.older_deleted) +
                            " oldest recordings to keep the spool within its limit");
  }
  if (trim.newest_deleted) return drop(contents.name, "it alone is larger than the spool's limit");
  counters_.written.fetch_add(1, std::memory_order_relaxed);
  log(LogLevel::info, "recorder: wrote " + (state.spool.folder() / contents.name).string() + " (" +
                          std::to_string(kept) + " frames, " + std::to_string(contents.can_frames.size()) +
                          " CAN frames)");
}

void Recorder::finish() {
  poll();
  Window& window = state_->window;
  if (!window.open || state_->ticks.size() == 0) return;
  window.end_tick = state_->ticks[state_->ticks.size() - 1].report.tick;
  seal_and_write();
}

void Recorder::run(const std::atomic<bool>& stop) {
  // Idle priority: the recorder runs when nothing else wants the CPU.
  sched_param idle{};
  pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle);
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      poll();
    } catch (const std::exception& failure) {
      log(LogLevel::error, std::string("recorder: ") + failure.what());
    }
    rt::sleep_unless_stopped(kPollPeriodNs, stop);
  }
  try {
    finish();
  } catch (const std::exception& failure) {
    log(LogLevel::error, std::string("recorder: ") + failure.what());
  }
}

}  // namespace lsre::daemon

// Hysteresis (paper equation 9): the binary unsafe state changes only when the
// watched signal leaves the band: unsafe at or below theta_low, safe again at
// or above theta_high, unchanged in between.
#pragma once

namespace lsre::models {

class Hysteresis {
 public:
  /// Requires theta_low < theta_high (checked when the model is loaded).
  Hysteresis(float theta_low, float theta_high) noexcept : low_(theta_low), high_(theta_high) {}

  /// Feeds one value of the signal; returns whether the state is now unsafe.
  /// A NaN leaves the state unchanged (the caller reports the fault).
  bool update(float signal) noexcept {
    if (signal <= low_) unsafe_ = true;
    if (signal >= high_) unsafe_ = false;
    return unsafe_;
  }

  void reset(bool unsafe = false) noexcept { unsafe_ = unsafe; }
  [[nodiscard]] bool unsafe() const noexcept { return unsafe_; }
  [[nodiscard]] float theta_low() const noexcept { return low_; }
  [[nodiscard]] float theta_high() const noexcept { return high_; }

 private:
  float low_;
  float high_;
  bool unsafe_ = false;
};

}  // namespace lsre::models

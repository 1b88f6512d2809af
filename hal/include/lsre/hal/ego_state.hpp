// Ego state from CAN: decodes the configured DBC signals of each received
// frame into the vehicle's motion (speed, longitudinal acceleration, yaw
// rate, steering angle) and its last commands (acceleration, steering), and
// publishes them through a Seqlock for the 100 ms tick. A quantity that has
// not been received within its timeout, or that decodes outside its DBC
// range, is flagged, never guessed.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lsre/hal/can_frame.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/socketcan.hpp"
#include "lsre/rt/seqlock.hpp"

namespace lsre::hal {

enum class EgoQuantity : std::uint8_t {
  speed,
  acceleration,
  yaw_rate,
  steering,
  acceleration_command,
  steering_command,
};
inline constexpr std::size_t kEgoQuantityCount = 6;

/// Where each quantity is on the bus: a message and a signal of the DBC.
struct EgoSignalMapping {
  EgoQuantity quantity;
  std::string message;
  std::string signal;
};

/// The mapping for config/ego.dbc.
std::vector<EgoSignalMapping> default_ego_mapping();

/// The quantity's name in the config: speed, accel, yaw_rate, steering,
/// accel_command, steering_command.
[[nodiscard]] std::string_view ego_quantity_name(EgoQuantity quantity) noexcept;

/// One config entry, `quantity = "Message.Signal"` (lsred.toml's [can.ego]
/// table), as a mapping. Throws DbcError naming the entry when the quantity
/// is unknown or the value is not Message.Signal. Whether the DBC has that
/// message and signal is checked when the EgoStateDecoder is built.
[[nodiscard]] EgoSignalMapping parse_ego_signal(std::string_view quantity, std::string_view message_and_signal);

/// The latest value of every quantity with its receive time (0: never received).
struct EgoState {
  std::array<double, kEgoQuantityCount> values{};
  std::array<std::int64_t, kEgoQuantityCount> received_ns{};
  std::uint32_t out_of_range =
      0;  ///< bit i: the last value of quantity i was outside its DBC range (value kept out of `values`)
};

/// Flags of EgoCheck::problems: bit i for quantity i.
struct EgoCheck {
  std::uint32_t stale = 0;         ///< not received within the timeout (or never)
  std::uint32_t out_of_range = 0;  ///< last frame's value outside the DBC range
  [[nodiscard]] bool ok() const noexcept { return stale == 0 && out_of_range == 0; }
};

/// Stale and out-of-range flags of `state` at time `now_ns`.
EgoCheck check_ego_state(const EgoState& state, std::int64_t now_ns, std::int64_t timeout_ns) noexcept;

class EgoStateDecoder {
 public:
  /// Resolves every mapping against `database`; throws DbcError naming the
  /// message or signal that is missing. Every quantity must be mapped once.
  EgoStateDecoder(const DbcDatabase& database, const std::vector<EgoSignalMapping>& mapping);
  EgoStateDecoder(const EgoStateDecoder&) = delete;  // routes point into the owned database
  EgoStateDecoder& operator=(const EgoStateDecoder&) = delete;

  /// Decodes a received frame (CAN thread): no allocation, no lock. Frames of
  /// unmapped ids, remote and error frames are ignored.
  void on_frame(const CanFrame& frame) noexcept;

  /// The state for readers (the tick reads it with try_load).
  [[nodiscard]] const rt::Seqlock<EgoState>& state() const noexcept { return published_; }

  /// The ids this decoder needs, standard or extended: the kernel filter list for SocketCan.
  [[nodiscard]] std::vector<CanIdFilter> filters() const;

 private:
  struct Route {
    const DbcMessage* message;
    const DbcSignal* signal;
    std::size_t quantity;
  };
  DbcDatabase database_;  // owned copy: routes point into it
  std::vector<Route> routes_;
  EgoState working_;  // the CAN thread's copy, published whole after each frame
  rt::Seqlock<EgoState> published_;
};

}  // namespace lsre::hal

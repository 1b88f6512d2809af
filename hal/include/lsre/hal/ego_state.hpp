// Ego state from CAN: decodes the configured DBC signals of each received
// frame into the vehicle's motion (speed, longitudinal acceleration, yaw
// rate, steering angle) and its last commands (acceleration, steering), and
// publishes them through a Seqlock for the 100 ms tick, in the units the
// model was trained with (m/s, m/s^2, rad/s, rad): a DBC signal in another
// unit is converted, one in an unknown or wrong unit is refused by name. A
// quantity that has not been received within its timeout, or that decodes
// outside its DBC range, is flagged, never guessed.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lsre/hal/can_frame.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/physical_unit.hpp"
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

/// What each quantity measures; the model expects it in that dimension's SI
/// unit. Speed is the vehicle's forward speed, steering and its command the
/// road-wheel angle (positive to the left), not the steering-wheel angle.
[[nodiscard]] PhysicalDimension ego_quantity_dimension(EgoQuantity quantity) noexcept;

/// Where each quantity is on the bus (a message and a signal of the DBC) and
/// how its value becomes the model's: the unit converted to SI, then
/// multiplied by `scale`, then negated when the sign signal says so.
struct EgoSignalMapping {
  EgoSignalMapping() = default;
  /// A signed signal in a unit the DBC states, taken as it is.
  EgoSignalMapping(EgoQuantity quantity_, std::string message_, std::string signal_)
      : quantity(quantity_), message(std::move(message_)), signal(std::move(signal_)) {}

  EgoQuantity quantity = EgoQuantity::speed;
  std::string message;
  std::string signal;
  /// The signal's unit when the DBC gives none or a wrong one; empty: the DBC's.
  std::string unit;
  /// A further factor after the unit's (1 / the steering ratio for a
  /// steering-wheel angle; -1 where the vehicle's positive is to the right).
  /// Stated, it also waives the check that a steering angle is a road wheel's.
  std::optional<double> scale;
  /// A signal of the same message that carries the sign of an unsigned
  /// magnitude; empty: the signal is signed itself.
  std::string sign_signal;
  /// The sign signal's value that means negative (any other is positive).
  double negative_when = 1.0;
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

/// A sign signal for `mapping`, "Message.Signal" of the same message: the
/// signal's name. Throws DbcError when it is not Message.Signal or names
/// another message (a magnitude and its sign must arrive in one frame).
[[nodiscard]] std::string parse_sign_signal(const EgoSignalMapping& mapping, std::string_view message_and_signal);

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
  /// quantity and the message, signal or unit that is missing or wrong.
  /// Every quantity must be mapped once.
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

  /// One line per quantity saying what is read and how it is converted
  /// ("speed = VehicleSpeed.Speed in km/h, x 0.277778 to m/s"), for the log.
  [[nodiscard]] const std::vector<std::string>& conversions() const noexcept { return conversions_; }

 private:
  struct Route {
    const DbcMessage* message;
    const DbcSignal* signal;
    const DbcSignal* sign;  // nullptr: the signal is signed itself
    double negative_when;
    double factor;  // the DBC's physical value to the model's unit
    std::size_t quantity;
  };
  Route resolve(const EgoSignalMapping& entry);
  /// The route's value in the model's unit; false when a signal is missing from the frame or out of range.
  [[nodiscard]] static bool read_value(const Route& route, std::span<const std::uint8_t> data, double& value) noexcept;

  DbcDatabase database_;  // owned copy: routes point into it
  std::vector<Route> routes_;
  std::vector<std::string> conversions_;
  EgoState working_;  // the CAN thread's copy, published whole after each frame
  rt::Seqlock<EgoState> published_;
};

}  // namespace lsre::hal

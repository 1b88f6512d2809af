// Ego state from CAN (see ego_state.hpp).
#include "lsre/hal/ego_state.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "number_text.hpp"

namespace lsre::hal {

std::vector<EgoSignalMapping> default_ego_mapping() {
  return {{EgoQuantity::speed, "EgoMotion", "Speed"},
          {EgoQuantity::acceleration, "EgoMotion", "LongitudinalAcceleration"},
          {EgoQuantity::yaw_rate, "EgoMotion", "YawRate"},
          {EgoQuantity::steering, "EgoSteering", "SteeringAngle"},
          {EgoQuantity::acceleration_command, "EgoCommand", "AccelerationCommand"},
          {EgoQuantity::steering_command, "EgoCommand", "SteeringCommand"}};
}

namespace {
constexpr std::array<std::string_view, kEgoQuantityCount> kQuantityNames = {
    "speed", "accel", "yaw_rate", "steering", "accel_command", "steering_command"};

// No road wheel turns 90 degrees; a wider steering range is a steering wheel's.
constexpr double kWidestRoadWheelAngle = std::numbers::pi / 2.0;

/// "Message.Signal" split in two, or nothing when it is not that.
std::optional<std::pair<std::string, std::string>> split_message_signal(std::string_view text) {
  const std::size_t dot = text.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == text.size() ||
      text.find('.', dot + 1) != std::string_view::npos) {
    return std::nullopt;
  }
  return std::pair{std::string(text.substr(0, dot)), std::string(text.substr(dot + 1))};
}

std::string refusal_prefix(const EgoSignalMapping& entry) {
  return "ego mapping: " + std::string(ego_quantity_name(entry.quantity)) + " = " + entry.message + "." + entry.signal +
         ": ";
}

bool is_bounded(const DbcSignal& signal) noexcept { return !(signal.minimum == 0.0 && signal.maximum == 0.0); }

/// The DBC's physical value, if the signal is in the frame and within its range.
bool read_within_range(const DbcSignal& signal, std::span<const std::uint8_t> data, double& value) noexcept {
  if (!fits(signal, data.size())) return false;  // a short frame: the signal is not in it
  value = decode(signal, data);
  return !is_bounded(signal) || (value >= signal.minimum && value <= signal.maximum);
}

/// The factor from the signal's unit to the model's, times the mapping's scale.
double model_unit_factor(const EgoSignalMapping& entry, const DbcSignal& signal) {
  const PhysicalDimension dimension = ego_quantity_dimension(entry.quantity);
  const std::string& unit = entry.unit.empty() ? signal.unit : entry.unit;
  const std::string expected = std::string(ego_quantity_name(entry.quantity)) + " is " +
                               std::string(dimension_name(dimension)) + " (" + accepted_units(dimension) + ")";
  if (unit.empty()) {
    throw DbcError(refusal_prefix(entry) +
                   "the DBC gives the signal no unit; state it in the mapping (unit = ...): " + expected);
  }
  const std::optional<double> factor = factor_to_si(dimension, unit);
  if (!factor.has_value()) {
    const std::optional<PhysicalDimension> other = dimension_of(unit);
    throw DbcError(refusal_prefix(entry) + (entry.unit.empty() ? "the DBC's unit '" : "the unit '") + unit + "' is " +
                   (other.has_value() ? std::string(dimension_name(*other)) : "not a unit lsre knows") + "; " +
                   expected);
  }
  return *factor * entry.scale.value_or(1.0);
}

/// A steering quantity must be a road-wheel angle; a DBC range wider than a
/// road wheel turns is refused unless the mapping states its scale.
void check_road_wheel_range(const EgoSignalMapping& entry, const DbcSignal& signal, double factor) {
  const bool steering = entry.quantity == EgoQuantity::steering || entry.quantity == EgoQuantity::steering_command;
  if (!steering || entry.scale.has_value() || !is_bounded(signal)) return;
  const double widest = std::max(std::abs(signal.minimum), std::abs(signal.maximum)) * std::abs(factor);
  if (widest > kWidestRoadWheelAngle) {
    throw DbcError(refusal_prefix(entry) + "its DBC range reaches " + number_text(widest) +
                   " rad, more than a road wheel turns (pi/2): a steering-wheel angle? State scale = 1 / the "
                   "steering ratio (scale = 1 if it is a road-wheel angle)");
  }
}

}  // namespace

PhysicalDimension ego_quantity_dimension(EgoQuantity quantity) noexcept {
  switch (quantity) {
    case EgoQuantity::speed:
      return PhysicalDimension::speed;
    case EgoQuantity::acceleration:
    case EgoQuantity::acceleration_command:
      return PhysicalDimension::acceleration;
    case EgoQuantity::yaw_rate:
      return PhysicalDimension::angular_rate;
    case EgoQuantity::steering:
    case EgoQuantity::steering_command:
      return PhysicalDimension::angle;
  }
  return PhysicalDimension::angle;
}

std::string_view ego_quantity_name(EgoQuantity quantity) noexcept {
  const auto index = static_cast<std::size_t>(quantity);
  return index < kQuantityNames.size() ? kQuantityNames[index] : std::string_view("unknown");
}

EgoSignalMapping parse_ego_signal(std::string_view quantity, std::string_view message_and_signal) {
  const auto* name = std::find(kQuantityNames.begin(), kQuantityNames.end(), quantity);
  if (name == kQuantityNames.end()) {
    throw DbcError("ego mapping: unknown quantity '" + std::string(quantity) +
                   "' (expected speed, accel, yaw_rate, steering, accel_command or steering_command)");
  }
  auto parts = split_message_signal(message_and_signal);
  if (!parts.has_value()) {
    throw DbcError("ego mapping: " + std::string(quantity) + " = '" + std::string(message_and_signal) +
                   "' is not \"Message.Signal\"");
  }
  return {static_cast<EgoQuantity>(name - kQuantityNames.begin()), std::move(parts->first), std::move(parts->second)};
}

std::string parse_sign_signal(const EgoSignalMapping& mapping, std::string_view message_and_signal) {
  auto parts = split_message_signal(message_and_signal);
  if (!parts.has_value()) {
    throw DbcError(refusal_prefix(mapping) + "sign '" + std::string(message_and_signal) +
                   "' is not \"Message.Signal\"");
  }
  if (parts->first != mapping.message) {
    throw DbcError(refusal_prefix(mapping) + "sign '" + std::string(message_and_signal) + "' is in message '" +
                   parts->first + "'; a sign must be in the magnitude's message ('" + mapping.message + "')");
  }
  return std::move(parts->second);
}

EgoCheck check_ego_state(const EgoState& state, std::int64_t now_ns, std::int64_t timeout_ns) noexcept {
  EgoCheck check;
  for (std::size_t i = 0; i < kEgoQuantityCount; ++i) {
    if (state.received_ns[i] == 0 || now_ns - state.received_ns[i] > timeout_ns) check.stale |= 1U << i;
  }
  check.out_of_range = state.out_of_range;
  return check;
}

EgoStateDecoder::EgoStateDecoder(const DbcDatabase& database, const std::vector<EgoSignalMapping>& mapping)
    : database_(database) {
  std::array<bool, kEgoQuantityCount> mapped{};
  for (const EgoSignalMapping& entry : mapping) {
    const auto quantity = static_cast<std::size_t>(entry.quantity);
    if (mapped[quantity]) throw DbcError("ego mapping: a quantity is mapped twice (signal '" + entry.signal + "')");
    routes_.push_back(resolve(entry));
    mapped[quantity] = true;
  }
  if (!std::all_of(mapped.begin(), mapped.end(), [](bool is_mapped) { return is_mapped; })) {
    throw DbcError(
        "ego mapping: every quantity (speed, acceleration, yaw rate, steering, both commands) needs a signal");
  }
}

EgoStateDecoder::Route EgoStateDecoder::resolve(const EgoSignalMapping& entry) {
  const DbcMessage* message = database_.message(entry.message);
  if (message == nullptr) throw DbcError("ego mapping: the DBC has no message '" + entry.message + "'");
  const DbcSignal* signal = message->signal(entry.signal);
  if (signal == nullptr) {
    throw DbcError("ego mapping: message '" + entry.message + "' has no signal '" + entry.signal + "'");
  }
  if (signal->multiplexing == Multiplexing::multiplexed) {
    throw DbcError("ego mapping: signal '" + entry.signal + "' is multiplexed; ego signals must be in every frame");
  }
  const DbcSignal* sign = nullptr;
  if (!entry.sign_signal.empty()) {
    sign = message->signal(entry.sign_signal);
    if (sign == nullptr) {
      throw DbcError(refusal_prefix(entry) + "message '" + entry.message + "' has no sign signal '" +
                     entry.sign_signal + "'");
    }
    if (sign->multiplexing == Multiplexing::multiplexed) {
      throw DbcError(refusal_prefix(entry) + "sign signal '" + entry.sign_signal + "' is multiplexed");
    }
    if (signal->is_signed) {
      throw DbcError(refusal_prefix(entry) +
                     "the signal is signed itself; a sign signal goes with an unsigned magnitude");
    }
  }
  const double factor = model_unit_factor(entry, *signal);
  check_road_wheel_range(entry, *signal, factor);

  std::string note = std::string(ego_quantity_name(entry.quantity)) + " = " + entry.message + "." + entry.signal +
                     " in " + (entry.unit.empty() ? signal->unit : entry.unit);
  if (sign != nullptr) {
    note += ", negative when " + entry.message + "." + entry.sign_signal + " = " + number_text(entry.negative_when);
  }
  note += ", x " + number_text(factor) + " to " + std::string(si_unit(ego_quantity_dimension(entry.quantity)));
  conversions_.push_back(std::move(note));
  return {message, signal, sign, entry.negative_when, factor, static_cast<std::size_t>(entry.quantity)};
}

bool EgoStateDecoder::read_value(const Route& route, std::span<const std::uint8_t> data, double& value) noexcept {
  if (!read_within_range(*route.signal, data, value)) return false;
  if (route.sign != nullptr) {
    double sign = 0.0;
    if (!read_within_range(*route.sign, data, sign)) return false;
    if (sign == route.negative_when) value = -value;
  }
  value *= route.factor;
  return true;
}

void EgoStateDecoder::on_frame(const CanFrame& frame) noexcept {
  if (frame.remote || frame.error) return;
  bool changed = false;
  const std::span<const std::uint8_t> data(frame.data.data(), frame.length);
  for (const Route& route : routes_) {
    if (route.message->id != frame.id || route.message->extended != frame.extended) continue;
    const std::uint32_t bit = 1U << route.quantity;
    changed = true;
    double value = 0.0;
    if (!read_value(route, data, value)) {
      working_.out_of_range |= bit;  // the last good value stays, but is flagged
      continue;
    }
    working_.out_of_range &= ~bit;
    working_.values[route.quantity] = value;
    working_.received_ns[route.quantity] = frame.timestamp_ns;
  }
  if (changed) published_.store(working_);
}

std::vector<CanIdFilter> EgoStateDecoder::filters() const {
  std::vector<CanIdFilter> filters;
  for (const Route& route : routes_) {
    const CanIdFilter filter{route.message->id, route.message->extended};
    const bool known = std::any_of(filters.begin(), filters.end(), [&](const CanIdFilter& other) {
      return other.id == filter.id && other.extended == filter.extended;
    });
    if (!known) filters.push_back(filter);
  }
  return filters;
}

}  // namespace lsre::hal

// Ego state from CAN (see ego_state.hpp).
#include "lsre/hal/ego_state.hpp"

#include <algorithm>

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
}  // namespace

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
  const std::size_t dot = message_and_signal.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == message_and_signal.size() ||
      message_and_signal.find('.', dot + 1) != std::string_view::npos) {
    throw DbcError("ego mapping: " + std::string(quantity) + " = '" + std::string(message_and_signal) +
                   "' is not \"Message.Signal\"");
  }
  return {static_cast<EgoQuantity>(name - kQuantityNames.begin()), std::string(message_and_signal.substr(0, dot)),
          std::string(message_and_signal.substr(dot + 1))};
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
    const DbcMessage* message = database_.message(entry.message);
    if (message == nullptr) throw DbcError("ego mapping: the DBC has no message '" + entry.message + "'");
    const DbcSignal* signal = message->signal(entry.signal);
    if (signal == nullptr) {
      throw DbcError("ego mapping: message '" + entry.message + "' has no signal '" + entry.signal + "'");
    }
    if (signal->multiplexing == Multiplexing::multiplexed) {
      throw DbcError("ego mapping: signal '" + entry.signal + "' is multiplexed; ego signals must be in every frame");
    }
    routes_.push_back({message, signal, quantity});
    mapped[quantity] = true;
  }
  if (!std::all_of(mapped.begin(), mapped.end(), [](bool is_mapped) { return is_mapped; })) {
    throw DbcError(
        "ego mapping: every quantity (speed, acceleration, yaw rate, steering, both commands) needs a signal");
  }
}

void EgoStateDecoder::on_frame(const CanFrame& frame) noexcept {
  if (frame.remote || frame.error) return;
  bool changed = false;
  for (const Route& route : routes_) {
    if (route.message->id != frame.id || route.message->extended != frame.extended) continue;
    const std::span<const std::uint8_t> data(frame.data.data(), frame.length);
    const std::uint32_t bit = 1U << route.quantity;
    changed = true;
    if (!fits(*route.signal, data.size())) {  // a short frame: the signal is not in it
      working_.out_of_range |= bit;
      continue;
    }
    const double value = decode(*route.signal, data);
    const DbcSignal& signal = *route.signal;
    const bool bounded = !(signal.minimum == 0.0 && signal.maximum == 0.0);
    if (bounded && (value < signal.minimum || value > signal.maximum)) {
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

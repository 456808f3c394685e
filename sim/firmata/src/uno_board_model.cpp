#include "relay/sim_firmata/uno_board_model.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <variant>

namespace relay::sim_firmata {
namespace {

using firmata::PinMode;

// The Servo library's reading of Servo.write(value): below this a value is an angle.
constexpr std::uint32_t kMinPulseWidthUs = 544;
constexpr double kMaxAngleDeg = 180.0;
constexpr std::uint8_t kFirstAnalogPin = 14;
constexpr std::uint8_t kAnalogResolutionBits = 10;
constexpr std::uint8_t kPwmResolutionBits = 8;
constexpr std::uint8_t kServoResolutionBits = 14;

bool is_digital(std::uint8_t pin) {
  return pin >= 2 && pin < UnoBoardModel::kTotalPins;
}
bool is_analog(std::uint8_t pin) {
  return pin >= kFirstAnalogPin && pin < UnoBoardModel::kTotalPins;
}
bool is_pwm(std::uint8_t pin) {
  return pin == 3 || pin == 5 || pin == 6 || pin == 9 || pin == 10 || pin == 11;
}
bool is_i2c(std::uint8_t pin) {
  return pin == 18 || pin == 19;
}

// The modes StandardFirmata's setPinModeCallback knows; others get "Unknown pin mode".
bool known_mode(PinMode mode) {
  switch (mode) {
    case PinMode::kInput:
    case PinMode::kOutput:
    case PinMode::kAnalog:
    case PinMode::kPwm:
    case PinMode::kServo:
    case PinMode::kI2c:
    case PinMode::kInputPullup:
      return true;
    default:
      return false;
  }
}

template <class... Fs>
struct Overloaded : Fs... {
  using Fs::operator()...;
};
template <class... Fs>
Overloaded(Fs...) -> Overloaded<Fs...>;

}  // namespace

void validate(const UnoBoardConfig& config) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("simulated UNO config: " + what);
  };
  if (!(config.servo_speed_deg_s > 0.0)) fail("servo_speed_deg_s must be above 0");
  if (!(config.initial_angle_deg >= 0.0 && config.initial_angle_deg <= kMaxAngleDeg)) {
    fail("initial_angle_deg must be within 0..180");
  }
  for (const std::uint8_t pin : config.pins_without_servo) {
    if (pin >= UnoBoardModel::kTotalPins) {
      fail("pins_without_servo: the UNO has no pin " + std::to_string(pin));
    }
  }
  if (config.gripper_pin && *config.gripper_pin >= UnoBoardModel::kTotalPins) {
    fail("gripper_pin: the UNO has no pin " + std::to_string(*config.gripper_pin));
  }
  if (config.protocol_major > 0x7F || config.protocol_minor > 0x7F ||
      config.firmware_major > 0x7F || config.firmware_minor > 0x7F) {
    fail("version numbers must be 0..127");
  }
}

UnoBoardModel::UnoBoardModel(UnoBoardConfig config, Clock::time_point power_on)
    : config_(std::move(config)) {
  validate(config_);
  pins_.reserve(kTotalPins);
  for (std::uint8_t pin = 0; pin < kTotalPins; ++pin) {
    pins_.push_back(
        Pin{PinMode::kOutput, false, std::nullopt, 0, false, 544, 2400,
            ServoMotion(config_.initial_angle_deg, config_.servo_speed_deg_s, power_on)});
  }
  reset_pins(power_on);
}

const UnoBoardModel::Pin& UnoBoardModel::pin_at(std::uint8_t pin) const {
  if (pin >= kTotalPins) {
    throw std::out_of_range("simulated UNO: no pin " + std::to_string(pin));
  }
  return pins_[pin];
}

firmata::CapabilityResponse UnoBoardModel::capabilities() const {
  firmata::CapabilityResponse response;
  for (std::uint8_t pin = 0; pin < kTotalPins; ++pin) {
    firmata::PinCapability capability;
    auto& modes = capability.modes;
    if (is_digital(pin)) {
      modes.push_back({PinMode::kInput, 1});
      modes.push_back({PinMode::kInputPullup, 1});
      modes.push_back({PinMode::kOutput, 1});
    }
    if (is_analog(pin)) modes.push_back({PinMode::kAnalog, kAnalogResolutionBits});
    if (is_pwm(pin)) modes.push_back({PinMode::kPwm, kPwmResolutionBits});
    const bool servo_removed =
        std::find(config_.pins_without_servo.begin(), config_.pins_without_servo.end(), pin) !=
        config_.pins_without_servo.end();
    if (is_digital(pin) && !servo_removed) {
      modes.push_back({PinMode::kServo, kServoResolutionBits});
    }
    if (is_i2c(pin)) modes.push_back({PinMode::kI2c, 1});
    response.pins.push_back(std::move(capability));
  }
  return response;
}

firmata::AnalogMappingResponse UnoBoardModel::analog_mapping() const {
  firmata::AnalogMappingResponse response;
  for (std::uint8_t pin = 0; pin < kTotalPins; ++pin) {
    response.channels.push_back(is_analog(pin) ? static_cast<std::uint8_t>(pin - kFirstAnalogPin)
                                               : firmata::kNoAnalogChannel);
  }
  return response;
}

void UnoBoardModel::reset_pins(Clock::time_point now) {
  for (std::uint8_t pin = 0; pin < kTotalPins; ++pin) {
    detach_servo(pin, now);
    set_level(pin, false, now);
    pins_[pin].state = 0;
    // 0 and 1 are the serial line: StandardFirmata's reset leaves them alone.
    pins_[pin].mode = is_analog(pin)    ? PinMode::kAnalog
                      : is_digital(pin) ? PinMode::kOutput
                                        : PinMode::kInput;
  }
}

firmata::Bytes UnoBoardModel::reset(Clock::time_point now) {
  ++resets_;
  decoder_.reset();
  reset_pins(now);
  firmata::Bytes out;
  if (config_.announce_on_reset && config_.answers_queries) {
    reply(firmata::ProtocolVersion{config_.protocol_major, config_.protocol_minor}, out);
    reply(firmata::FirmwareReport{config_.firmware_major, config_.firmware_minor,
                                  config_.firmware_name},
          out);
  }
  return out;
}

firmata::Bytes UnoBoardModel::receive(std::span<const std::uint8_t> bytes, Clock::time_point now) {
  firmata::Bytes out;
  for (const auto& result : decoder_.feed(bytes)) {
    if (!result.has_value()) {
      ++decode_errors_;
      spdlog::debug("simulated UNO: ignoring {}", firmata::describe(result.error()));
      continue;
    }
    if (received_.size() == kReceivedKept) received_.pop_front();
    received_.push_back(*result);
    handle(*result, now, out);
  }
  return out;
}

void UnoBoardModel::reply(const firmata::BoardMessage& message, firmata::Bytes& out) const {
  if (!config_.answers_queries) return;
  const firmata::Bytes bytes = firmata::encode_board_message(message);
  out.insert(out.end(), bytes.begin(), bytes.end());
}

void UnoBoardModel::handle(const firmata::HostMessage& message, Clock::time_point now,
                           firmata::Bytes& out) {
  spdlog::debug("simulated UNO: {}", firmata::describe(message));
  std::visit(
      Overloaded{
          [&](const firmata::ReportVersionQuery&) {
            reply(firmata::ProtocolVersion{config_.protocol_major, config_.protocol_minor}, out);
          },
          [&](const firmata::FirmwareQuery&) {
            reply(firmata::FirmwareReport{config_.firmware_major, config_.firmware_minor,
                                          config_.firmware_name},
                  out);
          },
          [&](const firmata::CapabilityQuery&) { reply(capabilities(), out); },
          [&](const firmata::AnalogMappingQuery&) { reply(analog_mapping(), out); },
          [&](const firmata::PinStateQuery& m) {
            firmata::PinStateResponse response{m.pin, std::nullopt, 0};
            if (m.pin < kTotalPins) {
              response.mode = pins_[m.pin].mode;
              response.state = pins_[m.pin].state;
            }
            reply(response, out);
          },
          [&](const firmata::SetPinMode& m) {
            if (!known_mode(m.mode)) {
              reply(firmata::StringData{"Unknown pin mode"}, out);
              return;
            }
            set_mode(m.pin, m.mode, now);
          },
          [&](const firmata::ServoConfig& m) {
            if (m.pin >= kTotalPins || !capabilities().supports(m.pin, PinMode::kServo)) return;
            // The model cannot map pulse widths to angles without a range.
            if (m.min_pulse_us >= m.max_pulse_us) {
              spdlog::warn("simulated UNO: SERVO_CONFIG pin {} with an empty pulse range {}..{} us",
                           m.pin, m.min_pulse_us, m.max_pulse_us);
              return;
            }
            detach_servo(m.pin, now);
            attach_servo(m.pin, m.min_pulse_us, m.max_pulse_us);
            pins_[m.pin].mode = PinMode::kServo;
          },
          [&](const firmata::AnalogWrite& m) { analog_write(m.pin, m.value, now); },
          [&](const firmata::ExtendedAnalogWrite& m) { analog_write(m.pin, m.value, now); },
          [&](const firmata::SetDigitalPinValue& m) {
            if (m.pin < kTotalPins && pins_[m.pin].mode == PinMode::kOutput) {
              pins_[m.pin].state = m.high ? 1 : 0;
              set_level(m.pin, m.high, now);
            }
          },
          [&](const firmata::DigitalWrite& m) {
            for (std::uint8_t bit = 0; bit < 8; ++bit) {
              const unsigned pin = m.port * 8U + bit;
              if (pin >= kTotalPins || pins_[pin].mode != PinMode::kOutput) continue;
              const bool high = ((m.levels >> bit) & 1U) != 0;
              pins_[pin].state = high ? 1 : 0;
              set_level(static_cast<std::uint8_t>(pin), high, now);
            }
          },
          [&](const firmata::SystemReset&) { reset_pins(now); },
          // Input reporting, the sampling interval, strings and unknown sysex change nothing
          // this model shows.
          [](const auto&) {},
      },
      message);
}

void UnoBoardModel::set_mode(std::uint8_t pin, PinMode mode, Clock::time_point now) {
  // StandardFirmata ignores a mode a pin cannot take, without a word.
  if (pin >= kTotalPins || !capabilities().supports(pin, mode)) return;
  Pin& target = pins_[pin];
  if (target.mode == PinMode::kServo && mode != PinMode::kServo) detach_servo(pin, now);
  if (mode == PinMode::kServo && !target.servo_attached) {
    attach_servo(pin, target.min_pulse_us, target.max_pulse_us);
  }
  target.mode = mode;
}

void UnoBoardModel::attach_servo(std::uint8_t pin, std::uint16_t min_pulse_us,
                                 std::uint16_t max_pulse_us) {
  Pin& target = pins_[pin];
  target.servo_attached = true;
  target.min_pulse_us = min_pulse_us;
  target.max_pulse_us = max_pulse_us;
  spdlog::info("simulated UNO: servo attached to pin {} ({}..{} us)", pin, min_pulse_us,
               max_pulse_us);
}

void UnoBoardModel::detach_servo(std::uint8_t pin, Clock::time_point now) {
  Pin& target = pins_[pin];
  if (!target.servo_attached) return;
  target.servo_attached = false;
  // Without pulses the horn stops where it is.
  target.motion.hold(now);
}

void UnoBoardModel::analog_write(std::uint8_t pin, std::uint32_t value, Clock::time_point now) {
  if (pin >= kTotalPins) return;
  Pin& target = pins_[pin];
  if (target.mode == PinMode::kPwm) {
    target.state = value;
    return;
  }
  if (target.mode != PinMode::kServo || !target.servo_attached) return;
  target.state = value;
  double angle_deg = 0.0;
  if (value < kMinPulseWidthUs) {
    angle_deg = std::min<double>(value, kMaxAngleDeg);
  } else {
    const double pulse_us = std::clamp<double>(value, target.min_pulse_us, target.max_pulse_us);
    angle_deg = (pulse_us - target.min_pulse_us) * kMaxAngleDeg /
                (target.max_pulse_us - target.min_pulse_us);
  }
  target.motion.command(angle_deg, now);
  spdlog::debug("simulated UNO: servo on pin {} -> {:.1f} deg", pin, angle_deg);
}

void UnoBoardModel::set_level(std::uint8_t pin, bool high, Clock::time_point now) {
  Pin& target = pins_[pin];
  if (target.level_high == high) return;
  target.level_high = high;
  target.level_changed_at = now;
  if (config_.gripper_pin && *config_.gripper_pin == pin) {
    spdlog::info("simulated UNO: gripper {}",
                 high == config_.gripper_closed_level_high ? "closed" : "open");
  }
}

PinMode UnoBoardModel::pin_mode(std::uint8_t pin) const {
  return pin_at(pin).mode;
}

double UnoBoardModel::angle_deg(std::uint8_t pin, Clock::time_point at) const {
  return pin_at(pin).motion.angle_deg(at);
}

ServoState UnoBoardModel::servo(std::uint8_t pin) const {
  const Pin& target = pin_at(pin);
  return ServoState{target.servo_attached,        target.min_pulse_us,
                    target.max_pulse_us,          target.motion.target_deg(),
                    target.motion.commanded_at(), target.motion.arrival_at()};
}

bool UnoBoardModel::level_high(std::uint8_t pin) const {
  return pin_at(pin).level_high;
}

std::optional<Clock::time_point> UnoBoardModel::level_changed_at(std::uint8_t pin) const {
  return pin_at(pin).level_changed_at;
}

std::optional<GripperState> UnoBoardModel::gripper() const {
  if (!config_.gripper_pin) return std::nullopt;
  const Pin& target = pins_[*config_.gripper_pin];
  return GripperState{target.level_high == config_.gripper_closed_level_high,
                      target.level_changed_at};
}

}  // namespace relay::sim_firmata

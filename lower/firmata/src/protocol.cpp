#include "relay/firmata/protocol.hpp"

#include <cstdio>

namespace relay::firmata {

std::string to_string(PinMode mode) {
  switch (mode) {
    case PinMode::kInput:
      return "INPUT";
    case PinMode::kOutput:
      return "OUTPUT";
    case PinMode::kAnalog:
      return "ANALOG";
    case PinMode::kPwm:
      return "PWM";
    case PinMode::kServo:
      return "SERVO";
    case PinMode::kShift:
      return "SHIFT";
    case PinMode::kI2c:
      return "I2C";
    case PinMode::kOneWire:
      return "ONEWIRE";
    case PinMode::kStepper:
      return "STEPPER";
    case PinMode::kEncoder:
      return "ENCODER";
    case PinMode::kSerial:
      return "SERIAL";
    case PinMode::kInputPullup:
      return "PULLUP";
  }
  char text[16];
  std::snprintf(text, sizeof text, "mode 0x%02x", static_cast<unsigned>(mode));
  return text;
}

}  // namespace relay::firmata

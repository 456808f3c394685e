#pragma once

// What a host sends a Firmata board, as values: encoded on the host side (the board client),
// decoded on the board side (the simulated board).

#include <cstdint>
#include <string>
#include <variant>

#include "relay/expected.hpp"
#include "relay/firmata/decode_error.hpp"
#include "relay/firmata/frame_splitter.hpp"
#include "relay/firmata/protocol.hpp"
#include "relay/firmata/shared_messages.hpp"

namespace relay::firmata {

struct ReportVersionQuery {  // 0xF9 alone
  bool operator==(const ReportVersionQuery&) const = default;
};
struct FirmwareQuery {  // F0 79 F7
  bool operator==(const FirmwareQuery&) const = default;
};
struct CapabilityQuery {  // F0 6B F7
  bool operator==(const CapabilityQuery&) const = default;
};
struct AnalogMappingQuery {  // F0 69 F7
  bool operator==(const AnalogMappingQuery&) const = default;
};
struct PinStateQuery {  // F0 6D pin F7
  std::uint8_t pin = 0;
  bool operator==(const PinStateQuery&) const = default;
};

struct SetPinMode {  // F4 pin mode
  std::uint8_t pin = 0;
  PinMode mode = PinMode::kInput;
  bool operator==(const SetPinMode&) const = default;
};

// F5 pin 0|1 (protocol 2.5): one output pin, without touching the rest of its port.
struct SetDigitalPinValue {
  std::uint8_t pin = 0;
  bool high = false;
  bool operator==(const SetDigitalPinValue&) const = default;
};

// DIGITAL_MESSAGE 0x90|port: the levels of the port's output pins, all eight at once.
struct DigitalWrite {
  std::uint8_t port = 0;
  std::uint8_t levels = 0;  // bit n = pin 8*port+n
  bool operator==(const DigitalWrite&) const = default;
};

// SERVO_CONFIG (servos.md): attaches a servo to the pin with this pulse range; StandardFirmata
// also sets the pin to SERVO mode.
struct ServoConfig {
  std::uint8_t pin = 0;
  std::uint16_t min_pulse_us = 544;  // the Arduino Servo library's defaults
  std::uint16_t max_pulse_us = 2400;
  bool operator==(const ServoConfig&) const = default;
};

// ANALOG_MESSAGE 0xE0|pin, pins 0-15: PWM duty or, on a SERVO pin, the servo's angle in whole
// degrees (values from 544 up are taken as a pulse width in microseconds by Servo.write()).
struct AnalogWrite {
  std::uint8_t pin = 0;
  std::uint16_t value = 0;  // 14 bits
  bool operator==(const AnalogWrite&) const = default;
};

// EXTENDED_ANALOG (0x6F): the same for any pin and for values beyond 14 bits.
struct ExtendedAnalogWrite {
  std::uint8_t pin = 0;
  std::uint32_t value = 0;  // up to 28 bits
  bool operator==(const ExtendedAnalogWrite&) const = default;
};

struct ReportAnalog {  // 0xC0|channel enable
  std::uint8_t channel = 0;
  bool enable = false;
  bool operator==(const ReportAnalog&) const = default;
};

struct ReportDigital {  // 0xD0|port enable
  std::uint8_t port = 0;
  bool enable = false;
  bool operator==(const ReportDigital&) const = default;
};

struct SamplingInterval {  // F0 7A lsb msb F7
  std::uint16_t interval_ms = 19;
  bool operator==(const SamplingInterval&) const = default;
};

struct SystemReset {  // 0xFF
  bool operator==(const SystemReset&) const = default;
};

using HostMessage =
    std::variant<ReportVersionQuery, FirmwareQuery, CapabilityQuery, AnalogMappingQuery,
                 PinStateQuery, SetPinMode, SetDigitalPinValue, DigitalWrite, ServoConfig,
                 AnalogWrite, ExtendedAnalogWrite, ReportAnalog, ReportDigital, SamplingInterval,
                 SystemReset, StringData, UnknownSysex>;

// The analog write a pin and value need: ANALOG_MESSAGE when both fit (pin <= 15, 14 bits),
// EXTENDED_ANALOG otherwise.
HostMessage analog_write(std::uint8_t pin, std::uint32_t value);

// "SERVO_CONFIG pin 9 544..2400 us", ... one line for logs.
std::string describe(const HostMessage& message);

// Interprets one frame the host sent (Direction::kToBoard framing).
Expected<HostMessage, DecodeError> decode_host_message(const Frame& frame);

bool is_encodable(const HostMessage& message);
// Throws std::invalid_argument when !is_encodable(message).
Bytes encode_host_message(const HostMessage& message);

}  // namespace relay::firmata

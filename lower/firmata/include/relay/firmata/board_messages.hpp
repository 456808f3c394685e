#pragma once

// What a Firmata board sends the host, as values: decoded from frames on the host side (the
// board client), encoded on the board side (the simulated board, tests).

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "relay/expected.hpp"
#include "relay/firmata/decode_error.hpp"
#include "relay/firmata/frame_splitter.hpp"
#include "relay/firmata/protocol.hpp"
#include "relay/firmata/shared_messages.hpp"

namespace relay::firmata {

// REPORT_VERSION reply, 0xF9 major minor: the protocol version (2.5 for StandardFirmata 2.5).
struct ProtocolVersion {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;

  bool operator==(const ProtocolVersion&) const = default;
};

// REPORT_FIRMWARE reply: the firmware's version and name ("StandardFirmata"; the sketch's file
// name without its extension), the name one byte per 7-bit pair.
struct FirmwareReport {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::string name;

  bool operator==(const FirmwareReport&) const = default;
};

struct ModeResolution {
  PinMode mode = PinMode::kInput;
  std::uint8_t resolution = 0;  // bits (analog 10, PWM 8, servo 14) or 1; a pin type for SERIAL

  bool operator==(const ModeResolution&) const = default;
};

struct PinCapability {
  std::vector<ModeResolution> modes;  // empty: a pin Firmata does not offer (RX/TX)

  bool supports(PinMode mode) const;
  bool operator==(const PinCapability&) const = default;
};

// CAPABILITY_RESPONSE: every pin of the board, in pin order, with the modes it supports.
struct CapabilityResponse {
  std::vector<PinCapability> pins;

  // False for a pin beyond the board's last.
  bool supports(std::uint8_t pin, PinMode mode) const;
  bool operator==(const CapabilityResponse&) const = default;
};

// ANALOG_MAPPING_RESPONSE: per pin, its analog channel or kNoAnalogChannel.
struct AnalogMappingResponse {
  std::vector<std::uint8_t> channels;

  std::optional<std::uint8_t> channel_of_pin(std::uint8_t pin) const;
  std::optional<std::uint8_t> pin_of_channel(std::uint8_t channel) const;
  bool operator==(const AnalogMappingResponse&) const = default;
};

// ANALOG_MESSAGE from the board: the value of analog input channel 0-15 (A0 = channel 0).
struct AnalogReport {
  std::uint8_t channel = 0;
  std::uint16_t value = 0;  // 14 bits

  bool operator==(const AnalogReport&) const = default;
};

// DIGITAL_MESSAGE from the board: the input levels of port 0-15 (pins 8*port .. 8*port+7).
struct DigitalReport {
  std::uint8_t port = 0;
  std::uint8_t levels = 0;  // bit n = pin 8*port+n

  bool operator==(const DigitalReport&) const = default;
};

// PIN_STATE_RESPONSE: the pin's mode and state (the value last written for outputs and servos).
// A board answers a pin it does not have with the pin alone: mode is then empty.
struct PinStateResponse {
  std::uint8_t pin = 0;
  std::optional<PinMode> mode;
  std::uint32_t state = 0;  // up to 28 bits (four 7-bit groups)

  bool operator==(const PinStateResponse&) const = default;
};

using BoardMessage =
    std::variant<ProtocolVersion, FirmwareReport, CapabilityResponse, AnalogMappingResponse,
                 AnalogReport, DigitalReport, PinStateResponse, StringData, UnknownSysex>;

// "PROTOCOL_VERSION 2.5", "FIRMWARE \"StandardFirmata\" 2.5", ... one line for logs.
std::string describe(const BoardMessage& message);

// Interprets one frame the board sent (Direction::kToHost framing).
Expected<BoardMessage, DecodeError> decode_board_message(const Frame& frame);

// False when a field does not fit the wire (a pin or channel beyond its range, a value beyond
// its bits, a mode of 0x7F or more, a state beyond 28 bits).
bool is_encodable(const BoardMessage& message);
// The message's bytes. Throws std::invalid_argument when !is_encodable(message): building an
// impossible message is the caller's bug, not a line condition.
Bytes encode_board_message(const BoardMessage& message);

}  // namespace relay::firmata

#pragma once

// The Firmata 2.x wire protocol's vocabulary (firmata/protocol: protocol.md, servos.md): command
// bytes, sysex ids and pin modes. A Firmata stream is MIDI-shaped: a byte with the top bit set
// starts a message, every byte after it up to the next such byte is 7-bit data, and sysex
// messages (0xF0 id payload... 0xF7) carry everything that does not fit a three-byte message.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace relay::firmata {

using Bytes = std::vector<std::uint8_t>;

// ---- Command bytes (the low nibble of 0x90/0xC0/0xD0/0xE0 is a port, channel or pin) --------
inline constexpr std::uint8_t kDigitalMessage = 0x90;
inline constexpr std::uint8_t kReportAnalog = 0xC0;
inline constexpr std::uint8_t kReportDigital = 0xD0;
inline constexpr std::uint8_t kAnalogMessage = 0xE0;
inline constexpr std::uint8_t kStartSysex = 0xF0;
inline constexpr std::uint8_t kSetPinMode = 0xF4;
inline constexpr std::uint8_t kSetDigitalPinValue = 0xF5;  // protocol 2.5 and later
inline constexpr std::uint8_t kEndSysex = 0xF7;
inline constexpr std::uint8_t kReportVersion = 0xF9;
inline constexpr std::uint8_t kSystemReset = 0xFF;

// ---- Sysex ids -------------------------------------------------------------------------------
inline constexpr std::uint8_t kExtendedIdSysex = 0x00;  // two more id bytes follow
inline constexpr std::uint8_t kAnalogMappingQuery = 0x69;
inline constexpr std::uint8_t kAnalogMappingResponse = 0x6A;
inline constexpr std::uint8_t kCapabilityQuery = 0x6B;
inline constexpr std::uint8_t kCapabilityResponse = 0x6C;
inline constexpr std::uint8_t kPinStateQuery = 0x6D;
inline constexpr std::uint8_t kPinStateResponse = 0x6E;
inline constexpr std::uint8_t kExtendedAnalog = 0x6F;
inline constexpr std::uint8_t kServoConfig = 0x70;
inline constexpr std::uint8_t kStringData = 0x71;
inline constexpr std::uint8_t kReportFirmware = 0x79;
inline constexpr std::uint8_t kSamplingInterval = 0x7A;

// Ends one pin's mode list in a capability response; the analog mapping's "no channel".
inline constexpr std::uint8_t kCapabilityPinEnd = 0x7F;
inline constexpr std::uint8_t kNoAnalogChannel = 0x7F;

inline constexpr std::uint16_t kMax14Bit = 0x3FFF;
inline constexpr std::uint8_t kMaxPin = 127;              // pin numbers are one data byte
inline constexpr std::uint8_t kMaxAnalogMessagePin = 15;  // 0xE0|pin; beyond it EXTENDED_ANALOG

// A sysex payload longer than this is dropped (and reported), so that a stream that starts a
// sysex and never ends it cannot grow a decoder's buffer without limit. An Arduino Mega's
// capability response, the longest reply a StandardFirmata board sends, is under 1 KiB.
inline constexpr std::size_t kMaxSysexBytes = 2048;

// Which end of the line a stream comes from: the two directions share the framing but not
// every message (0xF9 alone is the host's version query, 0xF9 major minor the board's reply).
enum class Direction : std::uint8_t {
  kToHost,   // bytes the board sends
  kToBoard,  // bytes the host sends
};

// Pin modes as SET_PIN_MODE and the capability response number them. Values outside the list
// (modes of later protocol versions) are kept as they are, never rejected.
enum class PinMode : std::uint8_t {
  kInput = 0x00,
  kOutput = 0x01,
  kAnalog = 0x02,
  kPwm = 0x03,
  kServo = 0x04,
  kShift = 0x05,
  kI2c = 0x06,
  kOneWire = 0x07,
  kStepper = 0x08,
  kEncoder = 0x09,
  kSerial = 0x0A,
  kInputPullup = 0x0B,
};

// "SERVO", "OUTPUT", ..., or "mode 0x0c" for one this list does not name.
std::string to_string(PinMode mode);

}  // namespace relay::firmata

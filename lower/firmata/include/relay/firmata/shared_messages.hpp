#pragma once

// Messages both ends may send.

#include <cstdint>
#include <string>

#include "relay/firmata/protocol.hpp"

namespace relay::firmata {

// STRING_DATA (0x71): text as 7-bit pairs, one pair per byte of the text. StandardFirmata uses
// it for its error messages ("Unknown pin mode").
struct StringData {
  std::string text;

  bool operator==(const StringData&) const = default;
};

// A sysex this library does not interpret (I2C replies, optional features, extended ids): kept
// whole so that a caller can, and so that nothing is lost silently.
struct UnknownSysex {
  std::uint8_t id = 0;
  Bytes payload;

  bool operator==(const UnknownSysex&) const = default;
};

}  // namespace relay::firmata

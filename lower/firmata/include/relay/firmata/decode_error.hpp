#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace relay::firmata {

enum class DecodeErrorCode : std::uint8_t {
  kStrayData,          // data bytes outside any message (length = how many)
  kUnknownCommand,     // a command byte Firmata does not define (length = data bytes skipped)
  kTruncatedMessage,   // a fixed-length message cut short by the next command byte
  kUnterminatedSysex,  // a sysex cut short by a command byte other than END_SYSEX
  kStrayEndSysex,      // END_SYSEX without a START_SYSEX
  kEmptySysex,         // START_SYSEX END_SYSEX: no id
  kSysexTooLong,       // the payload passed the decoder's limit; the rest up to its end is dropped
  kMalformedMessage,   // a known message whose bytes do not fit its layout (detail says how)
  kUnexpectedMessage,  // a Firmata message that this direction never carries
};

std::string_view to_string(DecodeErrorCode code);

// Sysex ids are 7-bit: this one is never read from a line.
inline constexpr std::uint8_t kNoSysexId = 0xFF;

// Why bytes were rejected, without text, so that a result costs no allocation; describe() makes
// the one line for logs. `command` is the command byte concerned (0xF0 for every sysex error),
// `sysex_id` the sysex id when one had been read.
struct DecodeError {
  DecodeErrorCode code = DecodeErrorCode::kStrayData;
  std::uint8_t command = 0;
  std::uint8_t sysex_id = kNoSysexId;
  std::size_t length = 0;   // bytes concerned (data bytes got, payload bytes, stray bytes)
  std::string_view detail;  // a static phrase for kMalformedMessage, else empty

  bool operator==(const DecodeError&) const = default;
};

// "malformed CAPABILITY_RESPONSE (sysex 0x6c, 7 bytes): a mode without its resolution".
std::string describe(const DecodeError& error);

// "REPORT_VERSION", "ANALOG_MESSAGE", "CAPABILITY_RESPONSE", ... for messages and logs;
// "command 0x85" / "sysex 0x42" for bytes the protocol does not name.
std::string command_name(std::uint8_t command);
std::string sysex_name(std::uint8_t sysex_id);

}  // namespace relay::firmata

#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace relay::laser {

// Why a SCIP 2.0 byte sequence was rejected. The codec reports these instead of throwing because
// it runs once per scan (40 Hz) and a corrupted line is an expected event on a real link.
enum class ScipFailureKind {
  kTruncated,         // the block does not end with the blank line (LF LF)
  kMissingStatus,     // no status line after the echo
  kMalformedLine,     // a line is too short or too long for its role
  kChecksumMismatch,  // a line's sum character does not match its content
  kBadCharacter,      // a character outside the 6-bit alphabet 0x30..0x6F
  kBadTimestamp,      // the timestamp line is not 4 encoded characters
  kPayloadLength,     // the joined data is not a whole number of values
  kBadKeyValue,       // a VV/PP/II line is not KEY:VALUE;sum
  kEchoMismatch,      // the echo is not the command that was sent
};

struct ScipFailure {
  ScipFailureKind kind = ScipFailureKind::kMalformedLine;
  std::size_t line_index = 0;  // 0 = echo line, 1 = status line, 2.. = data lines
  std::string detail;
};

std::string_view to_string(ScipFailureKind kind);
std::string describe(const ScipFailure& failure);

}  // namespace relay::laser

#pragma once

#include <chrono>
#include <cstdint>
#include <string_view>
#include <vector>

namespace relay::sim_drive {

// Command-line value syntax of relay-sim-drive. Every parser throws std::invalid_argument with
// the offending text and the expected form.

// "1,2,3,4": node ids 1..127, no duplicates.
std::vector<std::uint8_t> parse_node_list(std::string_view text);

// "NODE:CODE@SECONDS", e.g. "2:0x2310@1.5": node 2 raises EMCY 0x2310 1.5 s after start.
// CODE is hexadecimal (the way error codes are written), with or without "0x".
struct EmcyFaultSpec {
  std::uint8_t node_id = 0;
  std::uint16_t error_code = 0;
  std::chrono::milliseconds at{0};
};
EmcyFaultSpec parse_emcy_fault(std::string_view text);

// "NODE@SECONDS", e.g. "3@2": node 3 goes silent 2 s after start.
struct SilentSpec {
  std::uint8_t node_id = 0;
  std::chrono::milliseconds at{0};
};
SilentSpec parse_silent(std::string_view text);

// "NODE:INDEX:SUB:CODE" in hex, e.g. "1:6060:0:06090030": every SDO access of node 1 to
// 0x6060:00 is aborted with 0x06090030.
struct SdoAbortSpec {
  std::uint8_t node_id = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t abort_code = 0;
};
SdoAbortSpec parse_sdo_abort(std::string_view text);

}  // namespace relay::sim_drive

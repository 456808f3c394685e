#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "relay/expected.hpp"
#include "relay/laser/scip_failure.hpp"

namespace relay::laser {

// SCIP 2.0 framing, both directions, no I/O. The host client and the simulator share it so that
// what one encodes the other decodes by construction, and the tests pin it to byte-exact examples.
//
// Wire facts used here (Hokuyo "Communication Protocol Specification for SCIP2.0"):
//  * a reply is: echo LF, status(2) sum LF, data lines each ending "sum LF", then one more LF;
//  * sum = (sum of the line's bytes & 0x3F) + 0x30, computed over everything before the sum;
//    on VV/PP/II lines ("KEY:VALUE;sum") the ';' is excluded from the sum;
//  * values are big-endian groups of 6 bits, each group sent as (bits + 0x30), in 2, 3 or 4 chars;
//  * scan data is split into lines of at most 64 characters (plus the sum); one value may straddle
//    two lines, so the payload is the concatenation of all data lines;
//  * the scan timestamp is a 4-character value in milliseconds that wraps at 2^24.
inline constexpr std::size_t kScipDataLineChars = 64;
inline constexpr std::uint32_t kScipTimestampModulus = 1U << 24;
// "String Characters (Max. 16 letters)" (C-42-03320B section 7): the tag after ';'.
inline constexpr std::size_t kScipMaxTagChars = 16;
// The longest command the specification can form: MD/MS/ME with their 13 parameter digits, ';'
// and a 16-character tag (2 + 13 + 1 + 16). No valid command is longer, so a longer line is
// refused as a whole instead of being parsed.
inline constexpr std::size_t kScipMaxCommandChars = 32;

// What the lines after the status carry; decides how their sums are checked.
enum class ScipLineFormat {
  kEncoded,   // encoded data / timestamp: the sum covers every byte before it
  kKeyValue,  // VV, PP, II: "KEY:VALUE;sum", the sum excludes the ';'
};

struct ScipReply {
  std::string echo;                // the command line as echoed, without LF
  std::string status;              // "00", "99", "0E", ... (may be "0" for the SCIP1.1 reply)
  std::vector<std::string> lines;  // data lines with their sums verified and removed
};

// The echo of a measurement command split into its fields.
struct ScanCommandFields {
  std::string symbol;  // MD MS ME GD GS GE
  int start_step = 0;
  int end_step = 0;
  int cluster_count = 0;
  int scan_interval = 0;    // MD/MS/ME only
  int number_of_scans = 0;  // MD/MS/ME only; remaining scans in a data echo
  std::string tag;          // optional string after ';'
};

// Decoded body of an MD/MS/ME/GD/GS/GE data reply.
struct ScanPayload {
  std::uint32_t timestamp_ms = 0;
  std::vector<std::uint32_t> ranges_mm;
  std::vector<std::uint32_t> intensities;  // ME/GE only
};

enum class ScanEncoding {
  kTwoChar,             // MS/GS
  kThreeChar,           // MD/GD
  kThreeCharIntensity,  // ME/GE: range (3) + intensity (3) per step
};

using KeyValues = std::map<std::string, std::string, std::less<>>;

class ScipCodec {
 public:
  // --- character encoding ---------------------------------------------------------------------
  // Largest value representable in `chars` characters (6 bits each).
  static std::uint32_t max_value(std::size_t chars);
  // Returns std::nullopt for an empty input, more than 4 chars or a character outside 0x30..0x6F.
  static std::optional<std::uint32_t> decode_value(std::string_view chars);
  // Values that do not fit are saturated to max_value(chars): the sensor never sends a wrapped
  // range, and the simulator must not either.
  static std::string encode_value(std::uint32_t value, std::size_t chars);
  static void append_encoded(std::string& out, std::uint32_t value, std::size_t chars);

  // --- sums -----------------------------------------------------------------------------------
  static char checksum(std::string_view bytes);
  // `line` is content followed by its sum character, no LF.
  static bool verify_line(std::string_view line, ScipLineFormat format);

  // --- commands (host -> sensor) --------------------------------------------------------------
  // "<symbol><parameters>[;tag]\n". The tag must be at most 16 characters; not checked here.
  static std::string build_command(std::string_view symbol, std::string_view parameters = {},
                                   std::string_view tag = {});
  // MD/MS/ME: start(4) end(4) cluster(2) interval(1) scans(2).
  static std::string build_multi_scan_command(std::string_view symbol, int start_step, int end_step,
                                              int cluster_count, int scan_interval,
                                              int number_of_scans, std::string_view tag = {});
  // GD/GS/GE: start(4) end(4) cluster(2).
  static std::string build_single_scan_command(std::string_view symbol, int start_step,
                                               int end_step, int cluster_count,
                                               std::string_view tag = {});
  // Parses an echoed (or received) measurement command line, without LF. Fails (kMalformedLine,
  // line 0) for another command, a wrong parameter count or a parameter that is not decimal.
  static Expected<ScanCommandFields, ScipFailure> parse_scan_command(std::string_view line);

  // --- replies (sensor -> host) ---------------------------------------------------------------
  // `block` is one whole reply including the terminating blank line.
  static Expected<ScipReply, ScipFailure> parse_reply(
      std::string_view block, ScipLineFormat format = ScipLineFormat::kEncoded);
  static Expected<ScanPayload, ScipFailure> decode_scan(const ScipReply& reply,
                                                        ScanEncoding encoding);
  static Expected<KeyValues, ScipFailure> parse_key_values(const ScipReply& reply);

  // TM1 answer (C-42-03320B section 8.6): echo, "00", the sensor's time as one 4-character line.
  // Fails for another status, a missing time line or one that is not 4 encoded characters.
  static Expected<std::uint32_t, ScipFailure> decode_time_reply(const ScipReply& reply);

  // Encoding side, used by the simulator.
  static std::string encode_time_reply(std::string_view echo, std::uint32_t timestamp_ms);
  static std::string encode_status_reply(std::string_view echo, std::string_view status);
  static std::string encode_key_value_reply(
      std::string_view echo, std::string_view status,
      std::span<const std::pair<std::string, std::string>> fields);
  // Encodes ranges (and intensities when the encoding carries them) into the data payload.
  static std::string encode_scan_payload(std::span<const std::uint32_t> ranges_mm,
                                         std::span<const std::uint32_t> intensities,
                                         ScanEncoding encoding);
  // echo, status, timestamp line, the payload split into 64-character lines, blank line.
  static std::string encode_scan_reply(std::string_view echo, std::string_view status,
                                       std::uint32_t timestamp_ms, std::string_view payload);

  // Meaning of a status for a command symbol ("00" -> "command received without error").
  static std::string describe_status(std::string_view symbol, std::string_view status);
};

}  // namespace relay::laser

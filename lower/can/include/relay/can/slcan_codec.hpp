#pragma once

// The SLCAN (Lawicel CAN232/CANUSB ASCII) protocol as pure functions: no I/O, no allocation on the
// decode path. Both directions are covered so that the same code serves the host (SlcanTransport)
// and anything that emulates a USB-CAN adapter (the drive simulator, tests).
//
// Host -> adapter lines, each ended by '\r':
//   O open, C close, S0..S8 bitrate, V version, N serial number, F status flags,
//   Z0/Z1 timestamps off/on, tiiildd.. / Tiiiiiiiildd.. data frames, riiil / Riiiiiiiil remote.
// Adapter -> host:
//   '\r' ok, '\a' error (a lone BEL, no '\r'), 'z\r'/'Z\r' transmit acknowledgement (CANUSB),
//   Vhhss\r, Nxxxx\r, Fxx\r, and received frames in the transmit syntax, optionally followed by
//   a 4-hex-digit millisecond timestamp when Z1 is active.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relay/can/can_frame.hpp"
#include "relay/expected.hpp"

namespace relay::can::slcan {

inline constexpr char kOk = '\r';
inline constexpr char kError = '\a';
// Longest well-formed line: 'T' + 8 id + 1 dlc + 16 data + 4 timestamp.
inline constexpr std::size_t kMaxLineLength = 30;

enum class DecodeError : std::uint8_t {
  kEmptyLine,       // a frame or command was expected, the line is empty
  kUnknownCommand,  // first character is not a known command/reply
  kBadHex,          // a character that must be a hex digit is not
  kIdOutOfRange,    // 11-bit id > 0x7FF (3 hex digits allow up to 0xFFF) or 29-bit id > 0x1FFFFFFF
  kDlcTooLarge,     // dlc digit 9..F
  kLengthMismatch,  // line length disagrees with the dlc (too few/many data digits)
  kBadArgument,     // e.g. S9, Z2, trailing characters after O
  kLineTooLong,     // no terminator within kMaxLineLength characters (LineSplitter only)
};

std::string_view to_string(DecodeError error);

// Why a line was rejected and where: a code and an offset, no text, so that a result on the CAN
// loop's hot path is an Expected<T, SlcanError> on the stack and costs no allocation per frame.
// The text is made only by describe(), for logs.
struct SlcanError {
  DecodeError code = DecodeError::kUnknownCommand;
  std::size_t offset = 0;  // index into the line of the offending character
};

// "bad hex digit at offset 5 in line \"t60G8...\"": for logs and on_error, never on the hot path.
std::string describe(const SlcanError& error, std::string_view line);

// ---- Bitrates (Sn) ----------------------------------------------------------------------------

inline constexpr std::array<std::uint32_t, 9> kBitratesBps = {
    10'000, 20'000, 50'000, 100'000, 125'000, 250'000, 500'000, 800'000, 1'000'000};

// 500000 -> 6; nullopt when the bitrate is not in the S0..S8 table.
std::optional<std::uint8_t> bitrate_index(std::uint32_t bitrate_bps);

// ---- Frames -----------------------------------------------------------------------------------

// True when id fits the frame format and dlc <= 8.
bool is_encodable(const CanFrame& frame);

// "t6018" "2B40600006000000" "\r". Throws std::invalid_argument when !is_encodable(frame): an
// out-of-range frame is a programming error of the caller, not a bus condition.
std::string encode_frame(const CanFrame& frame);
// Adapter side: a received frame as an adapter with timestamps on (Z1) sends it.
std::string encode_frame(const CanFrame& frame, std::uint16_t timestamp_ms);

struct DecodedFrame {
  CanFrame frame;
  std::optional<std::uint16_t> timestamp_ms;
};

enum class TimestampMode : std::uint8_t {
  kAuto,      // accept both; 4 extra hex digits after the data are a timestamp
  kAbsent,    // exact length required
  kRequired,  // the 4 digits must be there
};

// Decodes one t/T/r/R line; a trailing '\r' is tolerated. Hex digits are accepted in either case.
Expected<DecodedFrame, SlcanError> decode_frame(std::string_view line,
                                                TimestampMode mode = TimestampMode::kAuto);

// ---- Host -> adapter commands -----------------------------------------------------------------

inline constexpr std::string_view kOpenCommand = "O\r";
inline constexpr std::string_view kCloseCommand = "C\r";
inline constexpr std::string_view kVersionCommand = "V\r";
inline constexpr std::string_view kSerialNumberCommand = "N\r";
inline constexpr std::string_view kStatusFlagsCommand = "F\r";

// "S6\r" for 500000; throws std::invalid_argument for a bitrate outside the table.
std::string bitrate_command(std::uint32_t bitrate_bps);
std::string_view timestamps_command(bool enabled);  // "Z1\r" / "Z0\r"

// ---- Adapter -> host replies ------------------------------------------------------------------

// Adapter side helpers for emulators.
inline constexpr std::string_view kOkReply = "\r";
inline constexpr std::string_view kErrorReply = "\a";
std::string_view transmit_ack_reply(bool extended);  // "Z\r" for T/R, "z\r" for t/r
std::string version_reply(std::uint8_t hardware, std::uint8_t software);  // "V1013\r"
std::string serial_number_reply(std::string_view serial);                 // "NA123\r"
std::string status_flags_reply(std::uint8_t flags);                       // "F00\r"

// ---- Byte stream -> lines ---------------------------------------------------------------------

// One unit of the byte stream: the text before a terminator and which terminator ended it.
// '\a' always ends a unit on its own because adapters send BEL without '\r'.
struct Line {
  std::string text;
  char terminator = kOk;  // '\r' or '\a'
  bool too_long = false;  // text was cut at kMaxLineLength; the rest up to the terminator is lost

  bool operator==(const Line&) const = default;
};

// Reassembles lines from arbitrary read chunks (serial reads split lines anywhere).
class LineSplitter {
 public:
  std::vector<Line> feed(std::string_view bytes);
  // Bytes received since the last terminator.
  std::string_view pending() const { return pending_; }
  void reset();

 private:
  std::string pending_;
  bool overflowed_ = false;
};

// What the adapter tells the host, classified.
struct AdapterReply {
  enum class Kind : std::uint8_t {
    kOk,            // '\r'
    kError,         // '\a'
    kTransmitAck,   // 'z\r' / 'Z\r'
    kVersion,       // text = "1013"
    kSerialNumber,  // text = "A123"
    kStatusFlags,   // status_flags set
    kFrame,         // frame set
  };
  Kind kind = Kind::kOk;
  DecodedFrame frame{};
  std::uint8_t status_flags = 0;
  std::string_view text;  // view into the parsed line (version / serial digits)
};

// Host side: classify one line received from the adapter. A BEL-terminated line with text
// before the BEL (or an overlong one) is an error about that text; the BEL itself is still one
// reply to attribute, which slcan::Receiver does.
Expected<AdapterReply, SlcanError> parse_adapter_reply(const Line& line,
                                                       TimestampMode mode = TimestampMode::kAuto);

// What the host asked the adapter to do, classified (adapter side).
struct AdapterCommand {
  enum class Kind : std::uint8_t {
    kOpen,
    kListenOnly,  // 'L': open without acknowledging/transmitting
    kClose,
    kSetBitrate,  // bitrate_bps set
    kVersion,
    kSerialNumber,
    kStatusFlags,
    kTimestamps,  // timestamps_enabled set
    kTransmit,    // frame set
  };
  Kind kind = Kind::kOpen;
  std::uint32_t bitrate_bps = 0;
  bool timestamps_enabled = false;
  CanFrame frame{};
};

// Adapter side: parse one '\r'-terminated line received from the host (terminator excluded,
// tolerated if present). Timestamps never appear in this direction.
Expected<AdapterCommand, SlcanError> parse_adapter_command(std::string_view line);

}  // namespace relay::can::slcan

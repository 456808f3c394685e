#pragma once

// The arm's Arduino as the lower computer sees it: a board running StandardFirmata on a serial
// line, brought up and checked before anything moves.
//
// Bring-up, all on the caller's io_context and never blocking it:
//   open the device (raw, 57600 8N1) -> the protocol version (an UNO resets when its port opens
//   and announces it once booted; asked for after startup_wait) -> REPORT_FIRMWARE, the name
//   checked -> CAPABILITY_QUERY, every servo pin checked for SERVO and the gripper pin for
//   OUTPUT -> ANALOG_MAPPING_QUERY -> SERVO_CONFIG and SET_PIN_MODE for each servo, SET_PIN_MODE
//   OUTPUT and the open level for the gripper -> PIN_STATE_QUERY of each configured pin, whose
//   mode must be the one set. Firmata acknowledges nothing, so the pin states are the proof that
//   the board took the configuration; only then is the board ready.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relay/expected.hpp"
#include "relay/firmata/board_messages.hpp"
#include "relay/firmata/decode_error.hpp"

namespace boost::asio {
class io_context;
}

namespace relay::firmata {

struct ServoPinConfig {
  std::uint8_t pin = 9;
  // The pulse widths of 0 and 180 degrees (SERVO_CONFIG); the Servo library's defaults.
  std::uint16_t min_pulse_us = 544;
  std::uint16_t max_pulse_us = 2400;
};

struct FirmataBoardConfig {
  std::string device = "/dev/ttyACM0";
  std::uint32_t baud_rate = 57600;  // StandardFirmata's Firmata.begin(57600)
  // The firmware name must start with this; empty accepts any Firmata firmware.
  std::string expected_firmware_prefix = "StandardFirmata";
  // Base, shoulder and elbow of the cell's arm.
  std::vector<ServoPinConfig> servos = {{9}, {10}, {11}};
  std::optional<std::uint8_t> gripper_pin = 7;
  bool gripper_closed_level_high = true;  // the level that closes the gripper
  // How long the board may take to announce itself after the port opens (the UNO's bootloader
  // runs first) before it is asked for its version.
  std::chrono::milliseconds startup_wait{2000};
  // How long each query (and the version query after startup_wait) may wait for its reply.
  std::chrono::milliseconds reply_timeout{1000};
};

// Throws std::invalid_argument naming the field: no servo and no gripper, a pin beyond 127, a
// pin configured twice, an empty pulse range or one beyond 14 bits, a zero baud rate or timeout.
void validate(const FirmataBoardConfig& config);

enum class BoardErrorKind : std::uint8_t {
  kOpenFailed,             // the device cannot be opened or set up
  kTimeout,                // a query got no reply in time
  kUnsupportedProtocol,    // not Firmata protocol 2.x (2.2 or later: the capability query)
  kWrongFirmware,          // a firmware name that does not start with the expected prefix
  kMissingCapability,      // a configured pin the board does not have or cannot use that way
  kConfigurationRejected,  // a pin's mode after configuration is not the one set
  kMalformedReply,         // the reply to a query does not decode
  kLineLost,               // EOF, EIO, hang-up, or a failed write on the serial line
  kBoardReset,             // the board announced itself again while ready: its pins are reset
  kNotReady,               // a command before the board is ready or after it failed
  kInvalidCommand,         // a command for a pin not configured, or an angle out of range
  kBoardWarning,           // not fatal: the board's STRING_DATA, or noise on the line
};

std::string_view to_string(BoardErrorKind kind);

struct BoardError {
  BoardErrorKind kind = BoardErrorKind::kTimeout;
  std::string message;  // one line, naming the device
};

// What bring-up learnt about the board.
struct BoardInfo {
  ProtocolVersion protocol;
  FirmwareReport firmware;
  CapabilityResponse capabilities;
  AnalogMappingResponse analog_mapping;
};

enum class BoardState : std::uint8_t {
  kClosed,
  kAwaitingVersion,
  kAwaitingFirmware,
  kAwaitingCapabilities,
  kAwaitingAnalogMapping,
  kVerifyingPins,
  kReady,
  kFailed,
};

std::string_view to_string(BoardState state);

class FirmataBoard {
 public:
  struct Handlers {
    std::function<void(const BoardInfo&)> on_ready;
    // Fatal: the line is closed when this runs, and the board stays failed.
    std::function<void(const BoardError&)> on_failure;
    // Not fatal (kBoardWarning): what the board says in STRING_DATA, bytes that are not Firmata.
    std::function<void(const BoardError&)> on_warning;
    // Every message the board sends, after bring-up has looked at it.
    std::function<void(const BoardMessage&)> on_message;
  };

  // Throws std::invalid_argument when validate(config) does.
  FirmataBoard(boost::asio::io_context& io, FirmataBoardConfig config);
  ~FirmataBoard();
  FirmataBoard(const FirmataBoard&) = delete;
  FirmataBoard& operator=(const FirmataBoard&) = delete;

  // Opens the device and starts bring-up. Results arrive through the handlers, never from
  // inside start(): an open failure too is posted to on_failure.
  void start(Handlers handlers);
  // Closes the line without reporting anything. Idempotent.
  void close();

  // A servo's angle in degrees, 0..180, sent as whole degrees (what StandardFirmata's
  // Servo.write() takes): ANALOG_MESSAGE for pins 0-15, EXTENDED_ANALOG beyond. Returns the
  // whole degrees sent.
  Expected<int, BoardError> write_servo_deg(std::uint8_t pin, double angle_deg);
  // Drives the gripper pin to the closed or open level: SET_DIGITAL_PIN_VALUE on protocol 2.5
  // and later, the pin's DIGITAL_MESSAGE port before. Returns the level driven (true = high).
  Expected<bool, BoardError> set_gripper(bool closed);

  BoardState state() const;
  bool ready() const { return state() == BoardState::kReady; }
  // Set once the board is ready.
  const std::optional<BoardInfo>& info() const;
  const FirmataBoardConfig& config() const;
  // Bytes written to the line and not yet taken by the kernel.
  std::size_t queued_bytes() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace relay::firmata

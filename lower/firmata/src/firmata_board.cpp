#include "relay/firmata/firmata_board.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <boost/asio/buffer.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "relay/firmata/host_messages.hpp"
#include "relay/firmata/stream_decoder.hpp"
#include "serial_line.hpp"

namespace relay::firmata {
namespace {

// Capability query and analog mapping came with protocol 2.2, SERVO_CONFIG with 2.1.
constexpr std::uint8_t kRequiredMajor = 2;
constexpr std::uint8_t kMinimumMinor = 2;
// SET_DIGITAL_PIN_VALUE came with 2.5.
constexpr std::uint8_t kPinValueMinor = 5;
constexpr double kMaxServoAngleDeg = 180.0;

std::string ms_text(std::chrono::milliseconds duration) {
  return std::to_string(duration.count()) + " ms";
}

std::string modes_text(const PinCapability& pin) {
  if (pin.modes.empty()) return "none";
  std::string text;
  for (const ModeResolution& entry : pin.modes) {
    if (!text.empty()) text += ", ";
    text += to_string(entry.mode);
  }
  return text;
}

std::string pins_text(const std::vector<ServoPinConfig>& servos) {
  std::string text;
  for (const ServoPinConfig& servo : servos) {
    if (!text.empty()) text += ", ";
    text += std::to_string(servo.pin);
  }
  return text.empty() ? "none" : text;
}

}  // namespace

void validate(const FirmataBoardConfig& config) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("firmata board config: " + what);
  };
  if (config.device.empty()) fail("device is empty");
  if (config.baud_rate == 0) fail("baud_rate is 0");
  if (config.servos.empty() && !config.gripper_pin) fail("neither servos nor a gripper pin");
  if (config.startup_wait.count() < 0) fail("startup_wait is negative");
  if (config.reply_timeout.count() <= 0) fail("reply_timeout must be positive");
  std::vector<std::uint8_t> pins;
  for (const ServoPinConfig& servo : config.servos) {
    const std::string name = "servo pin " + std::to_string(servo.pin);
    if (servo.pin > kMaxPin) fail(name + " is beyond 127");
    if (servo.min_pulse_us >= servo.max_pulse_us) {
      fail(name + ": min_pulse_us " + std::to_string(servo.min_pulse_us) +
           " is not below max_pulse_us " + std::to_string(servo.max_pulse_us));
    }
    if (servo.max_pulse_us > kMax14Bit) fail(name + ": max_pulse_us beyond 16383");
    pins.push_back(servo.pin);
  }
  if (config.gripper_pin) {
    if (*config.gripper_pin > kMaxPin) fail("gripper pin is beyond 127");
    pins.push_back(*config.gripper_pin);
  }
  std::sort(pins.begin(), pins.end());
  const auto twice = std::adjacent_find(pins.begin(), pins.end());
  if (twice != pins.end()) fail("pin " + std::to_string(*twice) + " is configured twice");
}

std::string_view to_string(BoardErrorKind kind) {
  switch (kind) {
    case BoardErrorKind::kOpenFailed:
      return "open failed";
    case BoardErrorKind::kTimeout:
      return "timeout";
    case BoardErrorKind::kUnsupportedProtocol:
      return "unsupported protocol";
    case BoardErrorKind::kWrongFirmware:
      return "wrong firmware";
    case BoardErrorKind::kMissingCapability:
      return "missing capability";
    case BoardErrorKind::kConfigurationRejected:
      return "configuration rejected";
    case BoardErrorKind::kMalformedReply:
      return "malformed reply";
    case BoardErrorKind::kLineLost:
      return "line lost";
    case BoardErrorKind::kBoardReset:
      return "board reset";
    case BoardErrorKind::kNotReady:
      return "not ready";
    case BoardErrorKind::kInvalidCommand:
      return "invalid command";
    case BoardErrorKind::kBoardWarning:
      return "board warning";
  }
  return "board error";
}

std::string_view to_string(BoardState state) {
  switch (state) {
    case BoardState::kClosed:
      return "closed";
    case BoardState::kAwaitingVersion:
      return "awaiting the protocol version";
    case BoardState::kAwaitingFirmware:
      return "awaiting the firmware name";
    case BoardState::kAwaitingCapabilities:
      return "awaiting the capability response";
    case BoardState::kAwaitingAnalogMapping:
      return "awaiting the analog mapping";
    case BoardState::kVerifyingPins:
      return "verifying the pin configuration";
    case BoardState::kReady:
      return "ready";
    case BoardState::kFailed:
      return "failed";
  }
  return "unknown";
}

struct FirmataBoard::Impl : std::enable_shared_from_this<Impl> {
  Impl(boost::asio::io_context& io_context, FirmataBoardConfig board_config)
      : io(io_context), config(std::move(board_config)), port(io_context), timer(io_context) {}

  boost::asio::io_context& io;
  FirmataBoardConfig config;
  boost::asio::serial_port port;
  boost::asio::steady_timer timer;
  Handlers handlers;
  BoardState state = BoardState::kClosed;
  BoardStreamDecoder decoder;
  std::array<std::uint8_t, 256> read_buffer{};
  Bytes outbox;          // accepted, not handed to async_write yet
  Bytes writing_buffer;  // the bytes of the outstanding async_write
  bool writing = false;
  std::uint64_t timer_sequence = 0;
  std::uint64_t session = 0;  // bumps at every start and close: stale handlers return
  BoardInfo pending;          // what bring-up has learnt so far
  std::optional<BoardInfo> info;
  std::vector<std::pair<std::uint8_t, PinMode>> pins_to_verify;
  std::size_t pins_verified = 0;
  bool version_asked = false;
  std::size_t noise_events = 0;  // decode errors during bring-up, for the timeout message
  std::uint8_t gripper_port_levels = 0;

  std::string name() const { return "firmata " + config.device; }

  // ---- lifecycle --------------------------------------------------------------------------

  void start(Handlers new_handlers) {
    if (state != BoardState::kClosed && state != BoardState::kFailed) {
      throw std::logic_error(name() + ": start() while " + std::string(to_string(state)));
    }
    handlers = std::move(new_handlers);
    ++session;
    decoder.reset();
    outbox.clear();
    writing = false;
    pending = BoardInfo{};
    info.reset();
    pins_to_verify.clear();
    pins_verified = 0;
    version_asked = false;
    noise_events = 0;
    gripper_port_levels = 0;

    const std::string why = detail::open_serial_line(port, config.device, config.baud_rate);
    if (!why.empty()) {
      state = BoardState::kFailed;
      BoardError error{BoardErrorKind::kOpenFailed, name() + ": " + why};
      spdlog::error("{}", error.message);
      boost::asio::post(io, [weak = weak_from_this(), error = std::move(error)] {
        if (const auto self = weak.lock()) self->notify(self->handlers.on_failure, error);
      });
      return;
    }
    state = BoardState::kAwaitingVersion;
    spdlog::info("{}: open at {} baud, awaiting the board's version", name(), config.baud_rate);
    start_read();
    arm_timer(config.startup_wait, [this] { on_startup_wait_over(); });
  }

  void close_line() {
    ++session;
    ++timer_sequence;
    timer.cancel();
    boost::system::error_code ignored;
    port.close(ignored);
    writing = false;
    outbox.clear();
    writing_buffer.clear();
    decoder.reset();
  }

  void close() {
    if (state == BoardState::kClosed) return;
    const bool was_open = port.is_open();
    close_line();
    if (state != BoardState::kFailed) state = BoardState::kClosed;
    if (was_open) spdlog::info("{}: closed", name());
  }

  void fail(BoardErrorKind kind, const std::string& what) {
    if (state == BoardState::kFailed || state == BoardState::kClosed) return;
    BoardError error{kind, name() + ": " + what};
    spdlog::error("{}", error.message);
    close_line();
    state = BoardState::kFailed;
    notify(handlers.on_failure, error);
  }

  void warn(const std::string& what) {
    BoardError warning{BoardErrorKind::kBoardWarning, name() + ": " + what};
    spdlog::warn("{}", warning.message);
    notify(handlers.on_warning, warning);
  }

  // Through a copy: the handler may destroy the board, and with it the handler itself.
  template <typename Handler, typename Argument>
  static void notify(const Handler& handler, const Argument& argument) {
    if (!handler) return;
    const Handler call = handler;
    call(argument);
  }

  bool running() const { return state != BoardState::kClosed && state != BoardState::kFailed; }

  // ---- timers -----------------------------------------------------------------------------

  template <typename OnExpiry>
  void arm_timer(std::chrono::milliseconds after, OnExpiry on_expiry) {
    const std::uint64_t sequence = ++timer_sequence;
    timer.expires_after(after);
    timer.async_wait(
        [weak = weak_from_this(), sequence, on_expiry](const boost::system::error_code& ec) {
          const auto self = weak.lock();
          if (!self || ec || sequence != self->timer_sequence || !self->running()) return;
          on_expiry();
        });
  }

  void await_reply() {
    arm_timer(config.reply_timeout, [this] { on_reply_timeout(); });
  }

  void on_startup_wait_over() {
    if (state != BoardState::kAwaitingVersion) return;
    spdlog::debug("{}: no version announced within {}, asking", name(),
                  ms_text(config.startup_wait));
    version_asked = true;
    send(ReportVersionQuery{});
    await_reply();
  }

  void on_reply_timeout() {
    std::string what;
    switch (state) {
      case BoardState::kAwaitingVersion:
        what = "no Firmata version within " + ms_text(config.startup_wait) + " of opening nor " +
               ms_text(config.reply_timeout) +
               " after REPORT_VERSION (is the board flashed with StandardFirmata, at " +
               std::to_string(config.baud_rate) + " baud?)";
        break;
      case BoardState::kAwaitingFirmware:
        what = "no reply to REPORT_FIRMWARE within " + ms_text(config.reply_timeout);
        break;
      case BoardState::kAwaitingCapabilities:
        what = "no reply to CAPABILITY_QUERY within " + ms_text(config.reply_timeout);
        break;
      case BoardState::kAwaitingAnalogMapping:
        what = "no reply to ANALOG_MAPPING_QUERY within " + ms_text(config.reply_timeout);
        break;
      case BoardState::kVerifyingPins:
        what = "no reply to PIN_STATE_QUERY of pin " +
               std::to_string(pins_to_verify[pins_verified].first) + " within " +
               ms_text(config.reply_timeout);
        break;
      default:
        return;
    }
    if (noise_events > 0) {
      what += "; " + std::to_string(noise_events) + " undecodable byte sequence(s) received";
    }
    fail(BoardErrorKind::kTimeout, what);
  }

  // ---- writing ----------------------------------------------------------------------------

  void send(const HostMessage& message) {
    spdlog::trace("{}: -> {}", name(), describe(message));
    const Bytes bytes = encode_host_message(message);
    outbox.insert(outbox.end(), bytes.begin(), bytes.end());
    pump();
  }

  void pump() {
    if (writing || outbox.empty() || !port.is_open()) return;
    writing_buffer.swap(outbox);
    outbox.clear();
    writing = true;
    boost::asio::async_write(
        port, boost::asio::buffer(writing_buffer),
        [weak = weak_from_this(), session_at_write = session](const boost::system::error_code& ec,
                                                              std::size_t) {
          const auto self = weak.lock();
          if (!self || ec == boost::asio::error::operation_aborted ||
              session_at_write != self->session) {
            return;
          }
          self->writing = false;
          if (ec) {
            self->fail(BoardErrorKind::kLineLost,
                       "serial line write failed: " + ec.message() + " (board unplugged?)");
            return;
          }
          self->pump();
        });
  }

  // ---- reading ----------------------------------------------------------------------------

  void start_read() {
    port.async_read_some(
        boost::asio::buffer(read_buffer),
        [weak = weak_from_this(), session_at_read = session](const boost::system::error_code& ec,
                                                             std::size_t count) {
          const auto self = weak.lock();
          if (!self || ec == boost::asio::error::operation_aborted ||
              session_at_read != self->session) {
            return;
          }
          if (ec) {
            const std::string reason =
                ec == boost::asio::error::eof ? std::string("end of file") : ec.message();
            self->fail(BoardErrorKind::kLineLost,
                       "serial line lost: " + reason + " (board unplugged or reset?)");
            return;
          }
          self->on_bytes(std::span<const std::uint8_t>(self->read_buffer.data(), count));
          if (self->running() && session_at_read == self->session) self->start_read();
        });
  }

  void on_bytes(std::span<const std::uint8_t> bytes) {
    const std::uint64_t session_now = session;
    for (auto& result : decoder.feed(bytes)) {
      if (result.has_value()) {
        on_message(*result);
      } else {
        on_decode_error(result.error());
      }
      // A handler may have closed, failed or restarted the board.
      if (!running() || session != session_now) return;
    }
  }

  // Whether a decode error is the awaited reply gone wrong (fatal) rather than noise.
  bool concerns_awaited_reply(const DecodeError& error) const {
    std::uint8_t awaited = 0;
    switch (state) {
      case BoardState::kAwaitingFirmware:
        awaited = kReportFirmware;
        break;
      case BoardState::kAwaitingCapabilities:
        awaited = kCapabilityResponse;
        break;
      case BoardState::kAwaitingAnalogMapping:
        awaited = kAnalogMappingResponse;
        break;
      case BoardState::kVerifyingPins:
        awaited = kPinStateResponse;
        break;
      default:
        return false;  // before the version, bytes around the board's reset are noise
    }
    if (error.command != kStartSysex || error.sysex_id != awaited) return false;
    return error.code == DecodeErrorCode::kMalformedMessage ||
           error.code == DecodeErrorCode::kUnterminatedSysex ||
           error.code == DecodeErrorCode::kSysexTooLong;
  }

  void on_decode_error(const DecodeError& error) {
    if (concerns_awaited_reply(error)) {
      fail(BoardErrorKind::kMalformedReply, "reply not understood: " + describe(error));
      return;
    }
    if (state != BoardState::kReady) ++noise_events;
    warn("ignoring bytes: " + describe(error));
  }

  void on_message(const BoardMessage& message) {
    spdlog::trace("{}: <- {}", name(), describe(message));
    if (const auto* text = std::get_if<StringData>(&message)) {
      warn("board says \"" + text->text + "\"");
    }
    switch (state) {
      case BoardState::kAwaitingVersion:
        if (const auto* version = std::get_if<ProtocolVersion>(&message)) {
          on_version(*version);
        }
        break;
      case BoardState::kAwaitingFirmware:
        if (const auto* firmware = std::get_if<FirmwareReport>(&message)) on_firmware(*firmware);
        break;
      case BoardState::kAwaitingCapabilities:
        if (const auto* caps = std::get_if<CapabilityResponse>(&message)) on_capabilities(*caps);
        break;
      case BoardState::kAwaitingAnalogMapping:
        if (const auto* mapping = std::get_if<AnalogMappingResponse>(&message)) {
          on_analog_mapping(*mapping);
        }
        break;
      case BoardState::kVerifyingPins:
        if (const auto* pin_state = std::get_if<PinStateResponse>(&message)) {
          on_pin_state(*pin_state);
        }
        break;
      case BoardState::kReady:
        // Every reply bring-up asked for has come, so a version now is the board's start-up
        // announcement: it has reset, its servos are detached and its pins back to defaults.
        if (const auto* version = std::get_if<ProtocolVersion>(&message)) {
          fail(BoardErrorKind::kBoardReset,
               "the board announced protocol " + std::to_string(version->major) + "." +
                   std::to_string(version->minor) +
                   " again: it has reset and lost its servo configuration");
        }
        break;
      default:
        break;
    }
    if (running()) notify(handlers.on_message, message);
  }

  // ---- bring-up ---------------------------------------------------------------------------

  void on_version(const ProtocolVersion& version) {
    const std::string text = std::to_string(version.major) + "." + std::to_string(version.minor);
    if (version.major != kRequiredMajor || version.minor < kMinimumMinor) {
      fail(BoardErrorKind::kUnsupportedProtocol,
           "the board speaks Firmata protocol " + text + "; this client needs 2." +
               std::to_string(kMinimumMinor) + " or a later 2.x");
      return;
    }
    spdlog::debug("{}: protocol {}{}", name(), text, version_asked ? "" : " (announced)");
    pending.protocol = version;
    state = BoardState::kAwaitingFirmware;
    send(FirmwareQuery{});
    await_reply();
  }

  void on_firmware(const FirmwareReport& firmware) {
    const std::string& prefix = config.expected_firmware_prefix;
    if (firmware.name.compare(0, prefix.size(), prefix) != 0) {
      fail(BoardErrorKind::kWrongFirmware,
           "the board runs firmware \"" + firmware.name + "\" " + std::to_string(firmware.major) +
               "." + std::to_string(firmware.minor) + ", expected a name starting with \"" +
               prefix + "\"");
      return;
    }
    pending.firmware = firmware;
    state = BoardState::kAwaitingCapabilities;
    send(CapabilityQuery{});
    await_reply();
  }

  // Empty when the pin can be used in that mode, else why not.
  static std::string pin_problem(const CapabilityResponse& caps, std::uint8_t pin, PinMode mode,
                                 const char* role) {
    if (pin >= caps.pins.size()) {
      return "the board has no pin " + std::to_string(pin) + " for the " + role + " (it has " +
             std::to_string(caps.pins.size()) + " pins)";
    }
    if (caps.pins[pin].supports(mode)) return {};
    return "pin " + std::to_string(pin) + " of the board has no " + to_string(mode) +
           " capability for the " + role + " (its modes: " + modes_text(caps.pins[pin]) + ")";
  }

  void on_capabilities(const CapabilityResponse& caps) {
    for (const ServoPinConfig& servo : config.servos) {
      const std::string problem = pin_problem(caps, servo.pin, PinMode::kServo, "servo");
      if (!problem.empty()) {
        fail(BoardErrorKind::kMissingCapability, problem);
        return;
      }
    }
    if (config.gripper_pin) {
      const std::string problem =
          pin_problem(caps, *config.gripper_pin, PinMode::kOutput, "gripper");
      if (!problem.empty()) {
        fail(BoardErrorKind::kMissingCapability, problem);
        return;
      }
    }
    pending.capabilities = caps;
    state = BoardState::kAwaitingAnalogMapping;
    send(AnalogMappingQuery{});
    await_reply();
  }

  void on_analog_mapping(const AnalogMappingResponse& mapping) {
    if (mapping.channels.size() != pending.capabilities.pins.size()) {
      warn("the analog mapping covers " + std::to_string(mapping.channels.size()) +
           " pins, the capability response " + std::to_string(pending.capabilities.pins.size()));
    }
    pending.analog_mapping = mapping;
    configure_pins();
  }

  void configure_pins() {
    pins_to_verify.clear();
    pins_verified = 0;
    for (const ServoPinConfig& servo : config.servos) {
      send(ServoConfig{servo.pin, servo.min_pulse_us, servo.max_pulse_us});
      send(SetPinMode{servo.pin, PinMode::kServo});
      pins_to_verify.emplace_back(servo.pin, PinMode::kServo);
    }
    if (config.gripper_pin) {
      send(SetPinMode{*config.gripper_pin, PinMode::kOutput});
      send_gripper_level(!config.gripper_closed_level_high);  // open
      pins_to_verify.emplace_back(*config.gripper_pin, PinMode::kOutput);
    }
    state = BoardState::kVerifyingPins;
    for (const auto& [pin, mode] : pins_to_verify) send(PinStateQuery{pin});
    await_reply();
  }

  void on_pin_state(const PinStateResponse& response) {
    const auto& [pin, mode] = pins_to_verify[pins_verified];
    if (response.pin != pin) return;  // not the one asked next: an answer to someone else
    if (!response.mode) {
      fail(BoardErrorKind::kConfigurationRejected,
           "the board says it has no pin " + std::to_string(pin));
      return;
    }
    if (*response.mode != mode) {
      fail(BoardErrorKind::kConfigurationRejected,
           "pin " + std::to_string(pin) + " is in mode " + to_string(*response.mode) +
               " after configuration, not " + to_string(mode));
      return;
    }
    if (++pins_verified < pins_to_verify.size()) {
      await_reply();
      return;
    }
    ++timer_sequence;
    timer.cancel();
    info = pending;
    state = BoardState::kReady;
    spdlog::info(
        "{}: ready: {} {}.{} (protocol {}.{}), {} pins; servos on {}{}", name(),
        info->firmware.name, info->firmware.major, info->firmware.minor, info->protocol.major,
        info->protocol.minor, info->capabilities.pins.size(), pins_text(config.servos),
        config.gripper_pin ? ", gripper on " + std::to_string(*config.gripper_pin) : std::string());
    const BoardInfo ready_info = *info;  // a handler that restarts the board resets info
    notify(handlers.on_ready, ready_info);
  }

  // ---- commands ---------------------------------------------------------------------------

  void send_gripper_level(bool high) {
    const std::uint8_t pin = *config.gripper_pin;
    if (pending.protocol.minor >= kPinValueMinor) {
      send(SetDigitalPinValue{pin, high});
      return;
    }
    // Before 2.5 only whole ports can be written; the gripper is the one output this client
    // drives, so the rest of its port stays low.
    const auto bit = static_cast<std::uint8_t>(1U << (pin % 8));
    gripper_port_levels = static_cast<std::uint8_t>(high ? (gripper_port_levels | bit)
                                                         : (gripper_port_levels & ~bit));
    send(DigitalWrite{static_cast<std::uint8_t>(pin / 8), gripper_port_levels});
  }

  Unexpected<BoardError> command_error(BoardErrorKind kind, const std::string& what) const {
    return Unexpected(BoardError{kind, name() + ": " + what});
  }

  Expected<int, BoardError> write_servo_deg(std::uint8_t pin, double angle_deg) {
    if (state != BoardState::kReady) {
      return command_error(BoardErrorKind::kNotReady,
                           "servo command while " + std::string(to_string(state)));
    }
    const bool configured =
        std::any_of(config.servos.begin(), config.servos.end(),
                    [pin](const ServoPinConfig& servo) { return servo.pin == pin; });
    if (!configured) {
      return command_error(
          BoardErrorKind::kInvalidCommand,
          "pin " + std::to_string(pin) +
              " is not a configured servo pin (configured: " + pins_text(config.servos) + ")");
    }
    if (!std::isfinite(angle_deg) || angle_deg < 0.0 || angle_deg > kMaxServoAngleDeg) {
      return command_error(BoardErrorKind::kInvalidCommand,
                           "servo pin " + std::to_string(pin) + " angle " +
                               std::to_string(angle_deg) + " deg is outside 0..180");
    }
    const int whole_deg = static_cast<int>(std::lround(angle_deg));
    send(analog_write(pin, static_cast<std::uint32_t>(whole_deg)));
    return whole_deg;
  }

  Expected<bool, BoardError> set_gripper(bool closed) {
    if (state != BoardState::kReady) {
      return command_error(BoardErrorKind::kNotReady,
                           "gripper command while " + std::string(to_string(state)));
    }
    if (!config.gripper_pin) {
      return command_error(BoardErrorKind::kInvalidCommand, "no gripper pin is configured");
    }
    const bool high = closed == config.gripper_closed_level_high;
    send_gripper_level(high);
    return high;
  }
};

FirmataBoard::FirmataBoard(boost::asio::io_context& io, FirmataBoardConfig config) {
  validate(config);
  impl_ = std::make_shared<Impl>(io, std::move(config));
}

FirmataBoard::~FirmataBoard() {
  impl_->handlers = {};
  impl_->close();
}

void FirmataBoard::start(Handlers handlers) {
  impl_->start(std::move(handlers));
}

void FirmataBoard::close() {
  impl_->close();
}

Expected<int, BoardError> FirmataBoard::write_servo_deg(std::uint8_t pin, double angle_deg) {
  return impl_->write_servo_deg(pin, angle_deg);
}

Expected<bool, BoardError> FirmataBoard::set_gripper(bool closed) {
  return impl_->set_gripper(closed);
}

BoardState FirmataBoard::state() const {
  return impl_->state;
}

const std::optional<BoardInfo>& FirmataBoard::info() const {
  return impl_->info;
}

const FirmataBoardConfig& FirmataBoard::config() const {
  return impl_->config;
}

std::size_t FirmataBoard::queued_bytes() const {
  return impl_->outbox.size() + (impl_->writing ? impl_->writing_buffer.size() : 0);
}

}  // namespace relay::firmata

// FirmataBoard, the arm's board client, end to end over real pseudo-terminals: against the
// simulated UNO (relay::sim_firmata) for bring-up, servos, gripper and the bad boards it can
// play, and against a scripted board for replies no well-behaved firmware sends.
#include "relay/firmata/firmata_board.hpp"

#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/firmata/host_messages.hpp"
#include "relay/firmata/stream_decoder.hpp"
#include "relay/sim_firmata/firmata_pty_board.hpp"
#include "relay/sim_firmata/uno_board_model.hpp"
#include "run_until.hpp"

namespace relay::firmata {
namespace {

using namespace std::chrono_literals;
using sim_firmata::Clock;
using sim_firmata::FirmataPtyBoard;
using sim_firmata::UnoBoardConfig;
using test::run_until;

// What the handlers saw, in order.
struct Outcome {
  std::optional<BoardInfo> ready;
  std::optional<BoardError> failure;
  std::vector<BoardError> warnings;
  std::vector<BoardMessage> messages;
  bool failure_before_ready = false;

  FirmataBoard::Handlers handlers() {
    return {[this](const BoardInfo& info) { ready = info; },
            [this](const BoardError& error) {
              failure = error;
              failure_before_ready = !ready;
            },
            [this](const BoardError& warning) { warnings.push_back(warning); },
            [this](const BoardMessage& message) { messages.push_back(message); }};
  }
};

bool contains(const std::vector<HostMessage>& messages, const HostMessage& wanted) {
  return std::find(messages.begin(), messages.end(), wanted) != messages.end();
}

std::vector<HostMessage> received_by(const FirmataPtyBoard& board) {
  const auto& received = board.model().received();
  return {received.begin(), received.end()};
}

// One line, naming the device, saying what is wrong.
void expect_reason(const BoardError& error, BoardErrorKind kind, const std::string& device,
                   const std::vector<std::string>& words) {
  EXPECT_EQ(error.kind, kind) << error.message;
  EXPECT_EQ(error.message.find('\n'), std::string::npos) << error.message;
  EXPECT_NE(error.message.find(device), std::string::npos) << error.message;
  for (const std::string& word : words) {
    EXPECT_NE(error.message.find(word), std::string::npos)
        << "\"" << word << "\" not in " << error.message;
  }
}

class FirmataBoardTest : public ::testing::Test {
 protected:
  FirmataBoardConfig client_config(const std::string& device) const {
    FirmataBoardConfig config;
    config.device = device;
    config.servos = {{9, 544, 2400}, {10, 600, 2300}, {11, 544, 2400}};
    config.gripper_pin = 7;
    config.startup_wait = 2000ms;  // the simulated board announces itself at once
    config.reply_timeout = 1000ms;
    return config;
  }

  // Until the board is ready or has failed.
  void bring_up(FirmataBoard& board, Outcome& outcome) {
    board.start(outcome.handlers());
    ASSERT_TRUE(run_until(io_, [&] { return outcome.ready || outcome.failure; }));
  }

  boost::asio::io_context io_;
};

// ---- A good board -------------------------------------------------------------------------

TEST_F(FirmataBoardTest, BringsUpAStandardFirmataUnoAndConfiguresItsPins) {
  FirmataPtyBoard uno(io_);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_FALSE(outcome.failure) << outcome.failure->message;
  ASSERT_TRUE(outcome.ready);
  EXPECT_TRUE(board.ready());
  EXPECT_EQ(outcome.ready->protocol, (ProtocolVersion{2, 5}));
  EXPECT_EQ(outcome.ready->firmware.name, "StandardFirmata");
  EXPECT_EQ(outcome.ready->capabilities.pins.size(), 20u);
  EXPECT_EQ(outcome.ready->analog_mapping.channel_of_pin(14), 0);
  ASSERT_TRUE(board.info());
  EXPECT_EQ(board.info()->firmware, outcome.ready->firmware);

  // The board took the configuration: servos attached with their pulse ranges, gripper output.
  const auto& model = uno.model();
  EXPECT_EQ(model.resets(), 1u);
  EXPECT_EQ(model.pin_mode(9), PinMode::kServo);
  EXPECT_EQ(model.pin_mode(10), PinMode::kServo);
  EXPECT_EQ(model.pin_mode(11), PinMode::kServo);
  EXPECT_EQ(model.servo(10).min_pulse_us, 600);
  EXPECT_EQ(model.servo(10).max_pulse_us, 2300);
  EXPECT_TRUE(model.servo(9).attached);
  EXPECT_EQ(model.pin_mode(7), PinMode::kOutput);
  EXPECT_FALSE(model.gripper()->closed);

  // In the order bring-up sends them: the queries, then each servo's config and mode.
  const std::vector<HostMessage> received = received_by(uno);
  const std::vector<HostMessage> first = {FirmwareQuery{}, CapabilityQuery{}, AnalogMappingQuery{},
                                          ServoConfig{9, 544, 2400},
                                          SetPinMode{9, PinMode::kServo}};
  ASSERT_GE(received.size(), first.size());
  EXPECT_EQ(std::vector<HostMessage>(received.begin(), received.begin() + 5), first);
  EXPECT_TRUE(contains(received, SetPinMode{7, PinMode::kOutput}));
  EXPECT_TRUE(contains(received, SetDigitalPinValue{7, false}));
  EXPECT_TRUE(contains(received, PinStateQuery{11}));
  EXPECT_TRUE(outcome.warnings.empty());
}

TEST_F(FirmataBoardTest, AServoReachesItsAngleInTheTimeItsSpeedImplies) {
  UnoBoardConfig sim;
  sim.servo_speed_deg_s = 120.0;
  sim.initial_angle_deg = 90.0;
  FirmataPtyBoard uno(io_, sim);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready);

  const auto sent = board.write_servo_deg(9, 30.2);
  ASSERT_TRUE(sent.has_value()) << sent.error().message;
  EXPECT_EQ(*sent, 30);  // whole degrees, what Servo.write() takes
  ASSERT_TRUE(run_until(io_, [&] { return uno.model().servo(9).target_deg == 30.0; }));

  // 60 degrees at 120 deg/s is half a second on the model's clock, from the command's arrival.
  const sim_firmata::ServoState servo = uno.model().servo(9);
  EXPECT_EQ(servo.arrival_at - servo.commanded_at, 500ms);
  EXPECT_NEAR(uno.model().angle_deg(9, servo.commanded_at + 250ms), 60.0, 1e-9);
  EXPECT_GT(uno.model().angle_deg(9, servo.arrival_at - 1ms), 30.0);
  EXPECT_DOUBLE_EQ(uno.model().angle_deg(9, servo.arrival_at), 30.0);
  // And the horn does get there.
  EXPECT_TRUE(run_until(io_, [&] { return uno.model().angle_deg(9, Clock::now()) == 30.0; }));
  // The other servos were not touched.
  EXPECT_DOUBLE_EQ(uno.model().angle_deg(10, Clock::now()), 90.0);
  EXPECT_TRUE(contains(received_by(uno), AnalogWrite{9, 30}));
}

TEST_F(FirmataBoardTest, ServosBeyondPin15GoAsExtendedAnalog) {
  FirmataPtyBoard uno(io_);
  FirmataBoardConfig config = client_config(uno.slave_path());
  config.servos.push_back({16, 544, 2400});  // A2
  FirmataBoard board(io_, config);
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready) << outcome.failure->message;
  ASSERT_TRUE(board.write_servo_deg(16, 45).has_value());
  ASSERT_TRUE(run_until(io_, [&] { return uno.model().servo(16).target_deg == 45.0; }));
  EXPECT_TRUE(contains(received_by(uno), ExtendedAnalogWrite{16, 45}));
}

TEST_F(FirmataBoardTest, TheGripperClosesAndOpens) {
  FirmataPtyBoard uno(io_);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready);

  const auto closed = board.set_gripper(true);
  ASSERT_TRUE(closed.has_value());
  EXPECT_TRUE(*closed);  // closed is the high level
  ASSERT_TRUE(run_until(io_, [&] { return uno.model().gripper()->closed; }));
  const auto closed_at = uno.model().gripper()->changed_at;
  ASSERT_TRUE(closed_at);

  ASSERT_TRUE(board.set_gripper(false).has_value());
  ASSERT_TRUE(run_until(io_, [&] { return !uno.model().gripper()->closed; }));
  ASSERT_TRUE(uno.model().gripper()->changed_at);
  EXPECT_GT(*uno.model().gripper()->changed_at, *closed_at);
  EXPECT_TRUE(contains(received_by(uno), SetDigitalPinValue{7, true}));
}

TEST_F(FirmataBoardTest, BeforeProtocol25TheGripperGoesAsAPortWrite) {
  UnoBoardConfig sim;
  sim.protocol_minor = 4;
  FirmataPtyBoard uno(io_, sim);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready);
  ASSERT_TRUE(board.set_gripper(true).has_value());
  ASSERT_TRUE(run_until(io_, [&] { return uno.model().gripper()->closed; }));
  // Pin 7 is bit 7 of port 0.
  EXPECT_TRUE(contains(received_by(uno), DigitalWrite{0, 0x80}));
  EXPECT_FALSE(contains(received_by(uno), SetDigitalPinValue{7, true}));
}

TEST_F(FirmataBoardTest, ABoardThatDoesNotAnnounceItselfIsAsked) {
  UnoBoardConfig sim;
  sim.announce_on_reset = false;
  FirmataPtyBoard uno(io_, sim);
  FirmataBoardConfig config = client_config(uno.slave_path());
  config.startup_wait = 50ms;
  FirmataBoard board(io_, config);
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready) << outcome.failure->message;
  ASSERT_FALSE(uno.model().received().empty());
  EXPECT_EQ(uno.model().received().front(), HostMessage(ReportVersionQuery{}));
}

TEST_F(FirmataBoardTest, ReopeningResetsTheBoardAndBringsItUpAgain) {
  FirmataPtyBoard uno(io_);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome first;
  bring_up(board, first);
  ASSERT_TRUE(first.ready);
  board.close();
  EXPECT_EQ(board.state(), BoardState::kClosed);
  ASSERT_TRUE(run_until(io_, [&] { return !uno.host_attached(); }));
  Outcome second;
  bring_up(board, second);
  ASSERT_TRUE(second.ready) << second.failure->message;
  EXPECT_EQ(uno.model().resets(), 2u);
}

TEST_F(FirmataBoardTest, CommandsOutsideTheConfigurationAreRefused) {
  FirmataPtyBoard uno(io_);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  const auto early = board.write_servo_deg(9, 10);
  ASSERT_FALSE(early.has_value());
  EXPECT_EQ(early.error().kind, BoardErrorKind::kNotReady);
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready);

  const auto wrong_pin = board.write_servo_deg(4, 10);
  ASSERT_FALSE(wrong_pin.has_value());
  expect_reason(wrong_pin.error(), BoardErrorKind::kInvalidCommand, uno.slave_path(),
                {"pin 4", "not a configured servo pin"});
  for (const double angle : {-0.6, 180.6, std::nan("")}) {
    const auto out_of_range = board.write_servo_deg(9, angle);
    ASSERT_FALSE(out_of_range.has_value()) << angle;
    expect_reason(out_of_range.error(), BoardErrorKind::kInvalidCommand, uno.slave_path(),
                  {"servo pin 9", "outside 0..180"});
  }
  EXPECT_TRUE(board.write_servo_deg(9, 180.0).has_value());
  EXPECT_TRUE(board.write_servo_deg(9, 0.0).has_value());
}

TEST_F(FirmataBoardTest, ABadConfigurationIsRefusedAtConstruction) {
  FirmataBoardConfig twice = client_config("/dev/null");
  twice.gripper_pin = 9;
  EXPECT_THROW(FirmataBoard(io_, twice), std::invalid_argument);
  FirmataBoardConfig empty_range = client_config("/dev/null");
  empty_range.servos[0].max_pulse_us = empty_range.servos[0].min_pulse_us;
  EXPECT_THROW(FirmataBoard(io_, empty_range), std::invalid_argument);
  FirmataBoardConfig nothing = client_config("/dev/null");
  nothing.servos.clear();
  nothing.gripper_pin.reset();
  EXPECT_THROW(FirmataBoard(io_, nothing), std::invalid_argument);
}

// ---- Bad boards: each a failure with its one-line reason -----------------------------------

TEST_F(FirmataBoardTest, AnotherFirmwareIsRefused) {
  UnoBoardConfig sim;
  sim.firmware_name = "AdvancedBlink";
  FirmataPtyBoard uno(io_, sim);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  EXPECT_FALSE(outcome.ready);
  expect_reason(*outcome.failure, BoardErrorKind::kWrongFirmware, uno.slave_path(),
                {"\"AdvancedBlink\"", "\"StandardFirmata\""});
  EXPECT_EQ(board.state(), BoardState::kFailed);
  EXPECT_FALSE(contains(received_by(uno), CapabilityQuery{}));
}

TEST_F(FirmataBoardTest, AnyFirmwareIsAcceptedWhenNoNameIsExpected) {
  UnoBoardConfig sim;
  sim.firmware_name = "ConfigurableFirmata";
  FirmataPtyBoard uno(io_, sim);
  FirmataBoardConfig config = client_config(uno.slave_path());
  config.expected_firmware_prefix.clear();
  FirmataBoard board(io_, config);
  Outcome outcome;
  bring_up(board, outcome);
  EXPECT_TRUE(outcome.ready);
}

TEST_F(FirmataBoardTest, AServoPinWithoutServoCapabilityIsRefused) {
  UnoBoardConfig sim;
  sim.pins_without_servo = {10};
  FirmataPtyBoard uno(io_, sim);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kMissingCapability, uno.slave_path(),
                {"pin 10", "SERVO", "PWM"});
  // Nothing was configured on a board that cannot take the configuration.
  EXPECT_FALSE(contains(received_by(uno), ServoConfig{9, 544, 2400}));
}

TEST_F(FirmataBoardTest, PinsTheBoardLacksAreRefused) {
  FirmataPtyBoard uno(io_);
  FirmataBoardConfig beyond = client_config(uno.slave_path());
  beyond.servos.push_back({25, 544, 2400});
  FirmataBoard board(io_, beyond);
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kMissingCapability, uno.slave_path(),
                {"no pin 25", "20 pins"});

  // The next open resets the board again once it has seen this one close.
  ASSERT_TRUE(run_until(io_, [&] { return !uno.host_attached(); }));
  FirmataBoardConfig gripper_on_rx = client_config(uno.slave_path());
  gripper_on_rx.gripper_pin = 0;  // the serial line's RX: no modes at all
  FirmataBoard second(io_, gripper_on_rx);
  Outcome second_outcome;
  bring_up(second, second_outcome);
  ASSERT_TRUE(second_outcome.failure);
  expect_reason(*second_outcome.failure, BoardErrorKind::kMissingCapability, uno.slave_path(),
                {"pin 0", "OUTPUT", "gripper"});
}

TEST_F(FirmataBoardTest, AnUnsupportedProtocolIsRefused) {
  UnoBoardConfig sim;
  sim.protocol_major = 3;
  sim.protocol_minor = 0;
  FirmataPtyBoard uno(io_, sim);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kUnsupportedProtocol, uno.slave_path(),
                {"3.0", "2.2"});
}

TEST_F(FirmataBoardTest, ASilentBoardTimesOutWithoutBlockingTheLoop) {
  UnoBoardConfig sim;
  sim.answers_queries = false;
  FirmataPtyBoard uno(io_, sim);
  FirmataBoardConfig config = client_config(uno.slave_path());
  config.startup_wait = 100ms;
  config.reply_timeout = 200ms;
  FirmataBoard board(io_, config);
  // Another timer on the same loop keeps ticking while the board waits.
  int ticks_before_failure = 0;
  Outcome outcome;
  boost::asio::steady_timer ticker(io_);
  std::function<void()> tick = [&] {
    ticker.expires_after(5ms);
    ticker.async_wait([&](const boost::system::error_code& ec) {
      if (ec || outcome.failure) return;
      ++ticks_before_failure;
      tick();
    });
  };
  tick();
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kTimeout, uno.slave_path(),
                {"no Firmata version", "100 ms", "200 ms", "57600 baud"});
  EXPECT_GT(ticks_before_failure, 0);
  // It was asked: the board heard the query and said nothing.
  EXPECT_TRUE(contains(received_by(uno), ReportVersionQuery{}));
  ticker.cancel();
}

TEST_F(FirmataBoardTest, UnpluggingTheLineMidRunFails) {
  FirmataPtyBoard uno(io_);
  FirmataBoard board(io_, client_config(uno.slave_path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready);
  ASSERT_TRUE(board.write_servo_deg(9, 45).has_value());
  uno.unplug();
  ASSERT_TRUE(run_until(io_, [&] { return outcome.failure.has_value(); }));
  EXPECT_FALSE(outcome.failure_before_ready);
  expect_reason(*outcome.failure, BoardErrorKind::kLineLost, uno.slave_path(),
                {"serial line lost"});
  EXPECT_EQ(board.state(), BoardState::kFailed);
  const auto after = board.write_servo_deg(9, 50);
  ASSERT_FALSE(after.has_value());
  EXPECT_EQ(after.error().kind, BoardErrorKind::kNotReady);
}

TEST_F(FirmataBoardTest, ADeviceThatCannotBeOpenedFailsThroughTheHandler) {
  for (const std::string device : {"/nonexistent/ttyACM9", "/dev/null"}) {
    FirmataBoard board(io_, client_config(device));
    Outcome outcome;
    board.start(outcome.handlers());
    EXPECT_FALSE(outcome.failure) << "reported from inside start()";
    ASSERT_TRUE(run_until(io_, [&] { return outcome.failure.has_value(); }));
    expect_reason(*outcome.failure, BoardErrorKind::kOpenFailed, device, {});
  }
}

// ---- A scripted board: replies no well-behaved firmware sends -------------------------------

// The master side of a pseudo-terminal on the test's loop. Each message the host sends is
// answered by the script, or, where the script has nothing to say, by a simulated UNO.
class ScriptedBoard {
 public:
  using Script = std::function<std::optional<Bytes>(const HostMessage&)>;

  ScriptedBoard(boost::asio::io_context& io, Script script)
      : master_(io), script_(std::move(script)) {
    std::array<char, 128> name{};
    int master = -1;
    if (::openpty(&master, &slave_, name.data(), nullptr, nullptr) != 0) {
      throw std::runtime_error("openpty failed");
    }
    path_ = name.data();
    termios attributes{};
    ::tcgetattr(slave_, &attributes);
    ::cfmakeraw(&attributes);
    ::tcsetattr(slave_, TCSANOW, &attributes);
    master_.assign(master);
    read();
  }
  ~ScriptedBoard() { ::close(slave_); }

  const std::string& path() const { return path_; }
  const std::vector<HostMessage>& received() const { return received_; }

  void send(const Bytes& bytes) {
    // A few bytes into a pty buffer of kilobytes: the write cannot block.
    if (::write(master_.native_handle(), bytes.data(), bytes.size()) !=
        static_cast<ssize_t>(bytes.size())) {
      ADD_FAILURE() << "short write to the pty";
    }
  }

 private:
  void read() {
    master_.async_read_some(
        boost::asio::buffer(buffer_),
        [this](const boost::system::error_code& ec, std::size_t count) {
          if (ec) return;
          for (const auto& result : decoder_.feed(std::span(buffer_.data(), count))) {
            if (!result.has_value()) continue;
            received_.push_back(*result);
            std::optional<Bytes> reply = script_(*result);
            if (!reply) reply = model_.receive(encode_host_message(*result), Clock::now());
            if (!reply->empty()) send(*reply);
          }
          read();
        });
  }

  boost::asio::posix::stream_descriptor master_;
  int slave_ = -1;
  std::string path_;
  Script script_;
  HostStreamDecoder decoder_;
  sim_firmata::UnoBoardModel model_;
  std::array<std::uint8_t, 256> buffer_{};
  std::vector<HostMessage> received_;
};

template <typename Query>
ScriptedBoard::Script answer(Bytes reply) {
  return [reply](const HostMessage& message) -> std::optional<Bytes> {
    if (std::holds_alternative<Query>(message)) return reply;
    return std::nullopt;
  };
}

class FirmataScriptedBoardTest : public FirmataBoardTest {
 protected:
  // The scripted board does not announce itself: ask at once.
  FirmataBoardConfig scripted_config(const std::string& device) const {
    FirmataBoardConfig config = client_config(device);
    config.startup_wait = 0ms;
    config.reply_timeout = 300ms;
    return config;
  }
};

TEST_F(FirmataScriptedBoardTest, AMalformedCapabilityResponseIsAMalformedReply) {
  // A mode without its resolution.
  ScriptedBoard scripted(io_, answer<CapabilityQuery>({0xF0, 0x6C, 0x00, 0xF7}));
  FirmataBoard board(io_, scripted_config(scripted.path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kMalformedReply, scripted.path(),
                {"CAPABILITY_RESPONSE", "without its resolution"});
}

TEST_F(FirmataScriptedBoardTest, AFirmwareReplyCutShortIsAMalformedReply) {
  ScriptedBoard scripted(io_, answer<FirmwareQuery>({0xF0, 0x79, 0x02, 0x05, 0x53, 0xF9, 2, 5}));
  FirmataBoard board(io_, scripted_config(scripted.path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kMalformedReply, scripted.path(),
                {"REPORT_FIRMWARE", "without END_SYSEX"});
}

TEST_F(FirmataScriptedBoardTest, AQueryLeftUnansweredTimesOut) {
  ScriptedBoard scripted(io_, answer<AnalogMappingQuery>({}));
  FirmataBoard board(io_, scripted_config(scripted.path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kTimeout, scripted.path(),
                {"ANALOG_MAPPING_QUERY", "300 ms"});
}

TEST_F(FirmataScriptedBoardTest, APinThatDidNotTakeItsModeIsRejected) {
  ScriptedBoard scripted(io_, [](const HostMessage& message) -> std::optional<Bytes> {
    const auto* query = std::get_if<PinStateQuery>(&message);
    if (query && query->pin == 10) {
      return encode_board_message(PinStateResponse{10, PinMode::kOutput, 0});
    }
    return std::nullopt;
  });
  FirmataBoard board(io_, scripted_config(scripted.path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.failure);
  expect_reason(*outcome.failure, BoardErrorKind::kConfigurationRejected, scripted.path(),
                {"pin 10", "OUTPUT", "SERVO"});
}

TEST_F(FirmataScriptedBoardTest, NoiseAndBoardStringsAreWarningsNotFailures) {
  // Bytes around the board's reset before its version, then a string once ready.
  ScriptedBoard scripted(io_, answer<ReportVersionQuery>({0x13, 0x37, 0xF9, 0x02, 0x05}));
  FirmataBoard board(io_, scripted_config(scripted.path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready) << outcome.failure->message;
  ASSERT_EQ(outcome.warnings.size(), 1u);
  expect_reason(outcome.warnings[0], BoardErrorKind::kBoardWarning, scripted.path(),
                {"2 stray data bytes"});
  scripted.send(encode_board_message(StringData{"Unknown pin mode"}));
  ASSERT_TRUE(run_until(io_, [&] { return outcome.warnings.size() == 2; }));
  expect_reason(outcome.warnings[1], BoardErrorKind::kBoardWarning, scripted.path(),
                {"\"Unknown pin mode\""});
  EXPECT_EQ(outcome.messages.back(), BoardMessage(StringData{"Unknown pin mode"}));
  EXPECT_TRUE(board.ready());
}

TEST_F(FirmataScriptedBoardTest, AVersionAnnouncedWhileReadyMeansTheBoardReset) {
  ScriptedBoard scripted(io_, [](const HostMessage&) { return std::optional<Bytes>(); });
  FirmataBoard board(io_, scripted_config(scripted.path()));
  Outcome outcome;
  bring_up(board, outcome);
  ASSERT_TRUE(outcome.ready);
  scripted.send(encode_board_message(ProtocolVersion{2, 5}));
  ASSERT_TRUE(run_until(io_, [&] { return outcome.failure.has_value(); }));
  expect_reason(*outcome.failure, BoardErrorKind::kBoardReset, scripted.path(),
                {"reset", "servo configuration"});
}

TEST_F(FirmataScriptedBoardTest, AHandlerMayDestroyTheBoard) {
  ScriptedBoard scripted(io_, answer<CapabilityQuery>({0xF0, 0x6C, 0x00, 0xF7}));
  auto board = std::make_unique<FirmataBoard>(io_, scripted_config(scripted.path()));
  bool failed = false;
  FirmataBoard::Handlers handlers;
  handlers.on_failure = [&](const BoardError&) {
    failed = true;
    board.reset();
  };
  board->start(handlers);
  ASSERT_TRUE(run_until(io_, [&] { return failed; }));
  EXPECT_EQ(board, nullptr);
  test::run_for(io_, 20ms);  // stale handlers of the destroyed board run and return
}

}  // namespace
}  // namespace relay::firmata

// The simulated UNO as bytes in and out, with time given: its replies are StandardFirmata's
// bytes, its servos move at their speed, its outputs remember when they changed.
#include "relay/sim_firmata/uno_board_model.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "relay/firmata/host_messages.hpp"
#include "relay/firmata/stream_decoder.hpp"

namespace relay::sim_firmata {
namespace {

using namespace std::chrono_literals;
using firmata::Bytes;
using firmata::PinMode;

const Clock::time_point kPowerOn{};

Bytes host_bytes(std::initializer_list<firmata::HostMessage> messages) {
  Bytes bytes;
  for (const auto& message : messages) {
    const Bytes one = firmata::encode_host_message(message);
    bytes.insert(bytes.end(), one.begin(), one.end());
  }
  return bytes;
}

std::vector<firmata::BoardMessage> board_messages(const Bytes& bytes) {
  firmata::BoardStreamDecoder decoder;
  std::vector<firmata::BoardMessage> messages;
  for (auto& result : decoder.feed(bytes)) {
    EXPECT_TRUE(result.has_value()) << firmata::describe(result.error());
    if (result.has_value()) messages.push_back(*result);
  }
  return messages;
}

TEST(SimUnoBoard, AnnouncesVersionAndFirmwareAfterAReset) {
  UnoBoardModel board({}, kPowerOn);
  const Bytes announcement = board.reset(kPowerOn + 1ms);
  // REPORT_VERSION 2.5, then REPORT_FIRMWARE 2.5 "StandardFirmata" as 7-bit pairs.
  const Bytes expected = {0xF9, 0x02, 0x05, 0xF0, 0x79, 0x02, 0x05, 0x53, 0x00, 0x74,
                          0x00, 0x61, 0x00, 0x6E, 0x00, 0x64, 0x00, 0x61, 0x00, 0x72,
                          0x00, 0x64, 0x00, 0x46, 0x00, 0x69, 0x00, 0x72, 0x00, 0x6D,
                          0x00, 0x61, 0x00, 0x74, 0x00, 0x61, 0x00, 0xF7};
  EXPECT_EQ(announcement, expected);
  EXPECT_EQ(board.resets(), 1u);
}

TEST(SimUnoBoard, AnswersTheQueries) {
  UnoBoardConfig config;
  config.firmware_name = "Blink";
  UnoBoardModel board(config, kPowerOn);
  const auto replies = board_messages(
      board.receive(host_bytes({firmata::ReportVersionQuery{}, firmata::FirmwareQuery{},
                                firmata::AnalogMappingQuery{}, firmata::PinStateQuery{14},
                                firmata::PinStateQuery{40}}),
                    kPowerOn));
  ASSERT_EQ(replies.size(), 5u);
  EXPECT_EQ(replies[0], firmata::BoardMessage(firmata::ProtocolVersion{2, 5}));
  EXPECT_EQ(replies[1], firmata::BoardMessage(firmata::FirmwareReport{2, 5, "Blink"}));
  const auto& mapping = std::get<firmata::AnalogMappingResponse>(replies[2]);
  ASSERT_EQ(mapping.channels.size(), 20u);
  for (std::uint8_t pin = 0; pin < 14; ++pin) EXPECT_EQ(mapping.channel_of_pin(pin), std::nullopt);
  for (std::uint8_t pin = 14; pin < 20; ++pin) EXPECT_EQ(mapping.channel_of_pin(pin), pin - 14);
  // A0 starts in ANALOG mode; a pin beyond the board is answered with the pin alone.
  EXPECT_EQ(replies[3], firmata::BoardMessage(firmata::PinStateResponse{14, PinMode::kAnalog, 0}));
  EXPECT_EQ(replies[4], firmata::BoardMessage(firmata::PinStateResponse{40, std::nullopt, 0}));
}

TEST(SimUnoBoard, CapabilityResponseIsTheUnos) {
  UnoBoardModel board({}, kPowerOn);
  const Bytes reply = board.receive(host_bytes({firmata::CapabilityQuery{}}), kPowerOn);
  // Pins 0 and 1 offer nothing; pin 2 INPUT, PULLUP, OUTPUT, SERVO 14; pin 3 the same with PWM 8
  // before SERVO (StandardFirmata's order).
  const Bytes start = {0xF0, 0x6C, 0x7F, 0x7F, 0x00, 0x01, 0x0B, 0x01, 0x01, 0x01, 0x04, 0x0E,
                       0x7F, 0x00, 0x01, 0x0B, 0x01, 0x01, 0x01, 0x03, 0x08, 0x04, 0x0E, 0x7F};
  ASSERT_GE(reply.size(), start.size());
  EXPECT_EQ(Bytes(reply.begin(), reply.begin() + static_cast<long>(start.size())), start);
  const auto messages = board_messages(reply);
  ASSERT_EQ(messages.size(), 1u);
  const auto& caps = std::get<firmata::CapabilityResponse>(messages[0]);
  ASSERT_EQ(caps.pins.size(), 20u);
  for (std::uint8_t pin = 2; pin < 20; ++pin) {
    EXPECT_TRUE(caps.supports(pin, PinMode::kServo)) << int(pin);
    EXPECT_TRUE(caps.supports(pin, PinMode::kOutput)) << int(pin);
    EXPECT_EQ(caps.supports(pin, PinMode::kPwm),
              pin == 3 || pin == 5 || pin == 6 || pin == 9 || pin == 10 || pin == 11)
        << int(pin);
    EXPECT_EQ(caps.supports(pin, PinMode::kAnalog), pin >= 14) << int(pin);
    EXPECT_EQ(caps.supports(pin, PinMode::kI2c), pin >= 18) << int(pin);
  }
  EXPECT_TRUE(caps.pins[0].modes.empty());
  EXPECT_TRUE(caps.pins[1].modes.empty());
}

TEST(SimUnoBoard, PinsWithoutServoLoseTheCapabilityAndIgnoreServoRequests) {
  UnoBoardConfig config;
  config.pins_without_servo = {10};
  UnoBoardModel board(config, kPowerOn);
  EXPECT_FALSE(board.capabilities().supports(10, PinMode::kServo));
  EXPECT_TRUE(board.capabilities().supports(10, PinMode::kPwm));
  EXPECT_TRUE(board.capabilities().supports(9, PinMode::kServo));
  board.receive(
      host_bytes({firmata::ServoConfig{10, 544, 2400}, firmata::SetPinMode{10, PinMode::kServo}}),
      kPowerOn);
  EXPECT_EQ(board.pin_mode(10), PinMode::kOutput);
  EXPECT_FALSE(board.servo(10).attached);
}

TEST(SimUnoBoard, ServoMovesTowardItsAngleAtItsSpeed) {
  UnoBoardConfig config;
  config.servo_speed_deg_s = 100.0;
  config.initial_angle_deg = 90.0;
  UnoBoardModel board(config, kPowerOn);
  const Clock::time_point t0 = kPowerOn + 10s;
  board.receive(host_bytes({firmata::ServoConfig{9, 600, 2400},
                            firmata::SetPinMode{9, PinMode::kServo}, firmata::AnalogWrite{9, 40}}),
                t0);
  const ServoState servo = board.servo(9);
  EXPECT_TRUE(servo.attached);
  EXPECT_EQ(servo.min_pulse_us, 600);
  EXPECT_EQ(servo.max_pulse_us, 2400);
  EXPECT_EQ(servo.target_deg, 40.0);
  EXPECT_EQ(servo.commanded_at, t0);
  // 50 degrees at 100 deg/s: half a second.
  EXPECT_EQ(servo.arrival_at, t0 + 500ms);
  EXPECT_DOUBLE_EQ(board.angle_deg(9, t0), 90.0);
  EXPECT_NEAR(board.angle_deg(9, t0 + 250ms), 65.0, 1e-9);
  EXPECT_GT(board.angle_deg(9, t0 + 499ms), 40.0);
  EXPECT_DOUBLE_EQ(board.angle_deg(9, t0 + 500ms), 40.0);
  EXPECT_DOUBLE_EQ(board.angle_deg(9, t0 + 1h), 40.0);

  // A new command mid-way starts from where the horn is.
  board.receive(host_bytes({firmata::AnalogWrite{9, 100}}), t0 + 250ms);
  EXPECT_NEAR(board.angle_deg(9, t0 + 250ms), 65.0, 1e-9);
  EXPECT_NEAR(board.angle_deg(9, t0 + 500ms), 90.0, 1e-9);
  EXPECT_EQ(board.servo(9).arrival_at, t0 + 600ms);
  EXPECT_DOUBLE_EQ(board.angle_deg(9, t0 + 600ms), 100.0);
}

TEST(SimUnoBoard, ServoWriteTakesDegreesBelow544AndPulseWidthsFrom544) {
  UnoBoardConfig config;
  config.servo_speed_deg_s = 1e9;
  UnoBoardModel board(config, kPowerOn);
  board.receive(host_bytes({firmata::ServoConfig{16, 544, 2400}}), kPowerOn);
  const auto angle_after = [&](std::uint32_t value) {
    board.receive(host_bytes({firmata::analog_write(16, value)}), kPowerOn + 1s);
    return board.servo(16).target_deg;
  };
  EXPECT_DOUBLE_EQ(angle_after(45), 45.0);
  EXPECT_DOUBLE_EQ(angle_after(300), 180.0);  // clamped like Servo.write()
  EXPECT_DOUBLE_EQ(angle_after(1472), 90.0);  // (1472 - 544) / 1856 of the way
  EXPECT_DOUBLE_EQ(angle_after(544), 0.0);
  EXPECT_DOUBLE_EQ(angle_after(9000), 180.0);  // clamped to the pulse range
  EXPECT_EQ(board.pin_mode(16), PinMode::kServo);
  // PIN_STATE_RESPONSE's state is the value last written.
  const auto replies =
      board_messages(board.receive(host_bytes({firmata::PinStateQuery{16}}), kPowerOn + 2s));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0],
            firmata::BoardMessage(firmata::PinStateResponse{16, PinMode::kServo, 9000}));
}

TEST(SimUnoBoard, OutputsRememberWhenTheyChanged) {
  UnoBoardModel board({}, kPowerOn);  // gripper on pin 7, closed when high
  ASSERT_TRUE(board.gripper().has_value());
  EXPECT_FALSE(board.gripper()->closed);
  EXPECT_EQ(board.gripper()->changed_at, std::nullopt);

  board.receive(
      host_bytes({firmata::SetPinMode{7, PinMode::kOutput}, firmata::SetDigitalPinValue{7, true}}),
      kPowerOn + 1s);
  EXPECT_TRUE(board.gripper()->closed);
  EXPECT_EQ(board.gripper()->changed_at, kPowerOn + 1s);
  // The same level again is no change.
  board.receive(host_bytes({firmata::SetDigitalPinValue{7, true}}), kPowerOn + 2s);
  EXPECT_EQ(board.gripper()->changed_at, kPowerOn + 1s);
  // A port write: pin 7 is bit 7 of port 0, pin 8 bit 0 of port 1.
  board.receive(host_bytes({firmata::DigitalWrite{0, 0x00}, firmata::DigitalWrite{1, 0x01}}),
                kPowerOn + 3s);
  EXPECT_FALSE(board.gripper()->closed);
  EXPECT_EQ(board.gripper()->changed_at, kPowerOn + 3s);
  EXPECT_TRUE(board.level_high(8));
  EXPECT_EQ(board.level_changed_at(8), kPowerOn + 3s);
  // Not an output: nothing changes.
  board.receive(
      host_bytes({firmata::SetPinMode{8, PinMode::kInput}, firmata::SetDigitalPinValue{8, false}}),
      kPowerOn + 4s);
  EXPECT_TRUE(board.level_high(8));
}

TEST(SimUnoBoard, SystemResetDetachesServosWhereTheyStand) {
  UnoBoardConfig config;
  config.servo_speed_deg_s = 10.0;
  UnoBoardModel board(config, kPowerOn);
  board.receive(host_bytes({firmata::ServoConfig{9, 544, 2400}, firmata::AnalogWrite{9, 180}}),
                kPowerOn);
  board.receive(host_bytes({firmata::SystemReset{}}), kPowerOn + 3s);
  EXPECT_FALSE(board.servo(9).attached);
  EXPECT_EQ(board.pin_mode(9), PinMode::kOutput);
  EXPECT_EQ(board.pin_mode(15), PinMode::kAnalog);
  EXPECT_NEAR(board.angle_deg(9, kPowerOn + 1h), 120.0, 1e-9);
  // Detached, a write moves nothing.
  board.receive(host_bytes({firmata::AnalogWrite{9, 0}}), kPowerOn + 4s);
  EXPECT_NEAR(board.angle_deg(9, kPowerOn + 1h), 120.0, 1e-9);
}

TEST(SimUnoBoard, UnknownModesAreAnsweredWithStandardFirmatasString) {
  UnoBoardModel board({}, kPowerOn);
  const auto replies = board_messages(
      board.receive(host_bytes({firmata::SetPinMode{9, static_cast<PinMode>(0x0C)}}), kPowerOn));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0], firmata::BoardMessage(firmata::StringData{"Unknown pin mode"}));
}

TEST(SimUnoBoard, ASilentBoardAnswersNothingButStillListens) {
  UnoBoardConfig config;
  config.answers_queries = false;
  UnoBoardModel board(config, kPowerOn);
  EXPECT_TRUE(board.reset(kPowerOn).empty());
  EXPECT_TRUE(board
                  .receive(host_bytes({firmata::ReportVersionQuery{}, firmata::CapabilityQuery{}}),
                           kPowerOn)
                  .empty());
  EXPECT_EQ(board.received().size(), 2u);
}

TEST(SimUnoBoard, GarbageIsCountedAndSkipped) {
  UnoBoardModel board({}, kPowerOn);
  const Bytes reply = board.receive(Bytes{0x12, 0x34, 0xF9}, kPowerOn);
  EXPECT_EQ(board.decode_errors(), 1u);
  EXPECT_EQ(board_messages(reply).size(), 1u);
}

TEST(SimUnoBoard, RejectsABadConfig) {
  UnoBoardConfig slow;
  slow.servo_speed_deg_s = 0.0;
  EXPECT_THROW(UnoBoardModel{slow}, std::invalid_argument);
  UnoBoardConfig missing_pin;
  missing_pin.pins_without_servo = {20};
  EXPECT_THROW(UnoBoardModel{missing_pin}, std::invalid_argument);
  UnoBoardModel board;
  EXPECT_THROW(board.angle_deg(20, Clock::now()), std::out_of_range);
}

}  // namespace
}  // namespace relay::sim_firmata

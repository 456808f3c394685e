#pragma once

// An Arduino UNO running StandardFirmata 2.5, as bytes in and bytes out: no I/O and no clock of
// its own (every call says what time it is), so tests can ask where a servo is at any instant.
//
// Modelled: the start-up announcement (REPORT_VERSION then REPORT_FIRMWARE) after each reset,
// the version, firmware, capability, analog mapping and pin state queries, SET_PIN_MODE,
// SERVO_CONFIG, ANALOG_MESSAGE / EXTENDED_ANALOG writes (on a SERVO pin, Servo.write(): below
// 544 an angle in degrees clamped to 180, from 544 a pulse width clamped to the servo's range),
// SET_DIGITAL_PIN_VALUE and DIGITAL_MESSAGE on OUTPUT pins, SYSTEM_RESET. Each servo's horn
// moves toward its commanded angle at servo_speed_deg_s. Not modelled: analog or digital input
// reporting, I2C, PWM output levels. Unlike the firmware, the model ignores a SERVO_CONFIG whose
// pulse range is empty (min >= max), which it could not map to angles.
//
// The UNO's 20 pins as StandardFirmata reports them: 0 and 1 (the USB serial line) offer no
// mode; 2-19 INPUT, PULLUP, OUTPUT and SERVO; 3, 5, 6, 9, 10, 11 also PWM; 14-19 (A0-A5) also
// ANALOG on channels 0-5; 18 and 19 (A4, A5) also I2C.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "relay/firmata/board_messages.hpp"
#include "relay/firmata/host_messages.hpp"
#include "relay/firmata/protocol.hpp"
#include "relay/firmata/stream_decoder.hpp"
#include "relay/sim_firmata/servo_motion.hpp"

namespace relay::sim_firmata {

struct UnoBoardConfig {
  std::string firmware_name = "StandardFirmata";
  std::uint8_t firmware_major = 2;
  std::uint8_t firmware_minor = 5;
  std::uint8_t protocol_major = 2;
  std::uint8_t protocol_minor = 5;
  // Pins whose SERVO capability is taken away (reported without it, SERVO requests ignored).
  std::vector<std::uint8_t> pins_without_servo;
  double servo_speed_deg_s = 300.0;  // a hobby servo's 0.2 s per 60 degrees
  double initial_angle_deg = 90.0;   // where every horn is at power-on
  bool announce_on_reset = true;     // send version and firmware once "booted"
  bool answers_queries = true;       // false: a board that never answers (another sketch)
  // Only for gripper(): which output is the gripper and which level closes it.
  std::optional<std::uint8_t> gripper_pin = 7;
  bool gripper_closed_level_high = true;
};

// Throws std::invalid_argument naming the field (a speed not above 0, an angle outside 0..180,
// a pin beyond the board).
void validate(const UnoBoardConfig& config);

struct ServoState {
  bool attached = false;
  std::uint16_t min_pulse_us = 544;
  std::uint16_t max_pulse_us = 2400;
  double target_deg = 0.0;
  Clock::time_point commanded_at{};
  Clock::time_point arrival_at{};
};

struct GripperState {
  bool closed = false;
  std::optional<Clock::time_point> changed_at;  // empty: never changed since power-on
};

class UnoBoardModel {
 public:
  static constexpr std::uint8_t kTotalPins = 20;

  explicit UnoBoardModel(UnoBoardConfig config = {}, Clock::time_point power_on = Clock::now());

  // Power-on or DTR reset (the UNO resets when its USB port is opened): pins back to their
  // defaults (A0-A5 ANALOG, 2-13 OUTPUT low), servos detached where they stand. Returns the
  // start-up announcement, empty when the board does not announce.
  firmata::Bytes reset(Clock::time_point now);
  // Bytes from the host in, the board's replies out.
  firmata::Bytes receive(std::span<const std::uint8_t> bytes, Clock::time_point now);

  // The pin's current mode; throws std::out_of_range beyond kTotalPins.
  firmata::PinMode pin_mode(std::uint8_t pin) const;
  // Where the pin's servo horn is at `at` (attached or not); throws std::out_of_range.
  double angle_deg(std::uint8_t pin, Clock::time_point at) const;
  ServoState servo(std::uint8_t pin) const;
  bool level_high(std::uint8_t pin) const;
  std::optional<Clock::time_point> level_changed_at(std::uint8_t pin) const;
  // Empty when the config names no gripper pin.
  std::optional<GripperState> gripper() const;

  firmata::CapabilityResponse capabilities() const;
  firmata::AnalogMappingResponse analog_mapping() const;

  // The last messages received (the oldest dropped beyond kReceivedKept), for tests.
  static constexpr std::size_t kReceivedKept = 4096;
  const std::deque<firmata::HostMessage>& received() const { return received_; }
  std::size_t decode_errors() const { return decode_errors_; }
  std::uint64_t resets() const { return resets_; }
  const UnoBoardConfig& config() const { return config_; }

 private:
  struct Pin {
    firmata::PinMode mode = firmata::PinMode::kOutput;
    bool level_high = false;
    std::optional<Clock::time_point> level_changed_at;
    std::uint32_t state = 0;  // PIN_STATE_RESPONSE's state: the value last written
    bool servo_attached = false;
    std::uint16_t min_pulse_us = 544;
    std::uint16_t max_pulse_us = 2400;
    ServoMotion motion;
  };

  const Pin& pin_at(std::uint8_t pin) const;
  void handle(const firmata::HostMessage& message, Clock::time_point now, firmata::Bytes& out);
  void reply(const firmata::BoardMessage& message, firmata::Bytes& out) const;
  void set_mode(std::uint8_t pin, firmata::PinMode mode, Clock::time_point now);
  void attach_servo(std::uint8_t pin, std::uint16_t min_pulse_us, std::uint16_t max_pulse_us);
  void detach_servo(std::uint8_t pin, Clock::time_point now);
  void analog_write(std::uint8_t pin, std::uint32_t value, Clock::time_point now);
  void set_level(std::uint8_t pin, bool high, Clock::time_point now);
  void reset_pins(Clock::time_point now);

  UnoBoardConfig config_;
  std::vector<Pin> pins_;
  firmata::HostStreamDecoder decoder_;
  std::deque<firmata::HostMessage> received_;
  std::size_t decode_errors_ = 0;
  std::uint64_t resets_ = 0;
};

}  // namespace relay::sim_firmata

// The simulated UNO (what a Firmata client's bytes do to it) on arbitrary host bytes, with time
// passing between chunks.
//
// Input: a sequence of steps, each one byte (low nibble: milliseconds to let pass, times 7; high
// nibble: chunk length, 0 meaning 16) then the chunk, and sometimes a reset (the port reopened).
// Asserted: every reply the board sends is well-formed Firmata (the host's decoder finds no error
// in the whole reply stream), servo angles stay finite within 0..180, time-ordered motion holds
// (a servo's angle at its arrival instant is its target).

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "relay/firmata/stream_decoder.hpp"
#include "relay/fuzz/byte_reader.hpp"
#include "relay/fuzz/check.hpp"
#include "relay/sim_firmata/uno_board_model.hpp"

namespace firmata = relay::firmata;
namespace sim = relay::sim_firmata;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // the board logs every servo it attaches
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  relay::fuzz::ByteReader in(data, size);
  sim::Clock::time_point now{};
  sim::UnoBoardConfig config;
  config.servo_speed_deg_s = 250.0;
  sim::UnoBoardModel board(config, now);
  firmata::BoardStreamDecoder replies;

  const auto check_replies = [&replies](const firmata::Bytes& bytes) {
    for (const auto& result : replies.feed(bytes)) RELAY_FUZZ_CHECK(result.has_value());
  };
  check_replies(board.reset(now));

  while (!in.empty()) {
    const auto step = in.take<std::uint8_t>();
    now += std::chrono::milliseconds(7 * (step & 0x0F));
    if (step == 0xFF) {
      check_replies(board.reset(now));
      continue;
    }
    const std::size_t length = (step >> 4) == 0 ? 16 : (step >> 4);
    const std::string chunk = in.take_bytes(length);
    check_replies(board.receive(
        std::span(reinterpret_cast<const std::uint8_t*>(chunk.data()), chunk.size()), now));

    for (std::uint8_t pin = 0; pin < sim::UnoBoardModel::kTotalPins; ++pin) {
      const double angle = board.angle_deg(pin, now);
      RELAY_FUZZ_CHECK(std::isfinite(angle) && angle >= 0.0 && angle <= 180.0);
      const sim::ServoState servo = board.servo(pin);
      RELAY_FUZZ_CHECK(servo.arrival_at >= servo.commanded_at);
      RELAY_FUZZ_CHECK(board.angle_deg(pin, servo.arrival_at) == servo.target_deg);
    }
  }
  // Nothing left half-sent: every reply was a whole message.
  RELAY_FUZZ_CHECK(replies.buffered() == 0);
  return 0;
}

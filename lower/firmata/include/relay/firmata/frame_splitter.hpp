#pragma once

// Firmata framing without meaning: bytes in, in any chunking, and out come whole messages (a
// command byte with its data, or a sysex with its id and payload) or the reason some bytes are
// not one. The stream decoders interpret the frames; the splitter alone keeps the resynchronising
// and the memory bound in one place for both directions.
//
// Resynchronisation: every byte with the top bit set starts a new message, so a message cut
// short is reported and the next one is still read; data bytes outside any message are
// skipped and reported as one run. Memory: a sysex is held up to max_sysex_bytes, then dropped
// until its end.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "relay/expected.hpp"
#include "relay/firmata/decode_error.hpp"
#include "relay/firmata/protocol.hpp"

namespace relay::firmata {

// One message as framed. Sysex: command = 0xF0, data = id then payload (END_SYSEX not kept).
struct Frame {
  std::uint8_t command = 0;
  Bytes data;

  bool operator==(const Frame&) const = default;
};

// Data bytes a fixed-length command carries in that direction; nullopt for START_SYSEX and for
// command bytes Firmata does not define.
std::optional<std::size_t> fixed_data_length(std::uint8_t command, Direction direction);

class FrameSplitter {
 public:
  using Item = Expected<Frame, DecodeError>;

  // A run of stray or skipped data bytes is reported at its end, or after this many bytes, so
  // that a stream of nothing but noise is still reported.
  static constexpr std::size_t kMaxReportedRun = 256;

  explicit FrameSplitter(Direction direction, std::size_t max_sysex_bytes = kMaxSysexBytes);

  // Appends what `bytes` complete, in stream order.
  void feed(std::span<const std::uint8_t> bytes, std::vector<Item>& out);

  // Bytes held for an incomplete message: at most max_sysex_bytes + 1 (a sysex id and payload).
  std::size_t buffered() const { return buffer_.size(); }
  Direction direction() const { return direction_; }
  // Forgets a partial message (the line was reopened).
  void reset();

 private:
  enum class State : std::uint8_t { kIdle, kFixed, kSysex, kSysexOverflow, kSkipping };

  void command_byte(std::uint8_t byte, std::vector<Item>& out);
  void data_byte(std::uint8_t byte, std::vector<Item>& out);
  void end_current(std::vector<Item>& out);
  void end_skip_run(std::vector<Item>& out);

  Direction direction_;
  std::size_t max_sysex_bytes_;
  State state_ = State::kIdle;
  std::uint8_t command_ = 0;    // the fixed message, or the unknown command being skipped
  std::size_t expected_ = 0;    // data bytes of the fixed message
  std::size_t run_length_ = 0;  // data bytes skipped so far (kSkipping)
  Bytes buffer_;
};

}  // namespace relay::firmata

#pragma once

// Byte streams to messages, one class per direction: a FrameSplitter for the framing and the
// direction's decode_*_message for the meaning. Results come in stream order and do not depend
// on how the bytes were chunked.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "relay/expected.hpp"
#include "relay/firmata/board_messages.hpp"
#include "relay/firmata/decode_error.hpp"
#include "relay/firmata/frame_splitter.hpp"
#include "relay/firmata/host_messages.hpp"

namespace relay::firmata {

// Host side: what the board sends.
class BoardStreamDecoder {
 public:
  using Result = Expected<BoardMessage, DecodeError>;

  explicit BoardStreamDecoder(std::size_t max_sysex_bytes = kMaxSysexBytes)
      : splitter_(Direction::kToHost, max_sysex_bytes) {}

  std::vector<Result> feed(std::span<const std::uint8_t> bytes);
  std::size_t buffered() const { return splitter_.buffered(); }
  void reset() { splitter_.reset(); }

 private:
  FrameSplitter splitter_;
  std::vector<FrameSplitter::Item> frames_;
};

// Board side: what the host sends.
class HostStreamDecoder {
 public:
  using Result = Expected<HostMessage, DecodeError>;

  explicit HostStreamDecoder(std::size_t max_sysex_bytes = kMaxSysexBytes)
      : splitter_(Direction::kToBoard, max_sysex_bytes) {}

  std::vector<Result> feed(std::span<const std::uint8_t> bytes);
  std::size_t buffered() const { return splitter_.buffered(); }
  void reset() { splitter_.reset(); }

 private:
  FrameSplitter splitter_;
  std::vector<FrameSplitter::Item> frames_;
};

}  // namespace relay::firmata

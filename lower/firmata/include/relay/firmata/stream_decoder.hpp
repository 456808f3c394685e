#pragma once

// Byte streams to messages, one decoder per direction: a FrameSplitter for the framing and the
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

// One direction's decoder: Message is BoardMessage on the host side (what the board sends) and
// HostMessage on the board side (what the host sends).
template <typename Message>
class StreamDecoder {
 public:
  using Result = Expected<Message, DecodeError>;

  explicit StreamDecoder(std::size_t max_sysex_bytes = kMaxSysexBytes);

  std::vector<Result> feed(std::span<const std::uint8_t> bytes);
  std::size_t buffered() const { return splitter_.buffered(); }
  void reset() { splitter_.reset(); }

 private:
  FrameSplitter splitter_;
  std::vector<FrameSplitter::Item> frames_;
};

using BoardStreamDecoder = StreamDecoder<BoardMessage>;
using HostStreamDecoder = StreamDecoder<HostMessage>;

extern template class StreamDecoder<BoardMessage>;
extern template class StreamDecoder<HostMessage>;

}  // namespace relay::firmata

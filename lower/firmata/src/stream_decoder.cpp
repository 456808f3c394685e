#include "relay/firmata/stream_decoder.hpp"

#include <type_traits>

namespace relay::firmata {

template <typename Message>
StreamDecoder<Message>::StreamDecoder(std::size_t max_sysex_bytes)
    : splitter_(std::is_same_v<Message, BoardMessage> ? Direction::kToHost : Direction::kToBoard,
                max_sysex_bytes) {}

template <typename Message>
std::vector<typename StreamDecoder<Message>::Result> StreamDecoder<Message>::feed(
    std::span<const std::uint8_t> bytes) {
  splitter_.feed(bytes, frames_);
  std::vector<Result> results;
  results.reserve(frames_.size());
  for (FrameSplitter::Item& item : frames_) {
    if (!item.has_value()) {
      results.push_back(Unexpected(item.error()));
    } else if constexpr (std::is_same_v<Message, BoardMessage>) {
      results.push_back(decode_board_message(*item));
    } else {
      results.push_back(decode_host_message(*item));
    }
  }
  frames_.clear();
  return results;
}

template class StreamDecoder<BoardMessage>;
template class StreamDecoder<HostMessage>;

}  // namespace relay::firmata

#include "relay/firmata/stream_decoder.hpp"

namespace relay::firmata {
namespace {

template <typename Result, typename Decode>
std::vector<Result> interpret(std::vector<FrameSplitter::Item>& frames, Decode decode) {
  std::vector<Result> results;
  results.reserve(frames.size());
  for (FrameSplitter::Item& item : frames) {
    if (item.has_value()) {
      results.push_back(decode(*item));
    } else {
      results.push_back(Unexpected(item.error()));
    }
  }
  frames.clear();
  return results;
}

}  // namespace

std::vector<BoardStreamDecoder::Result> BoardStreamDecoder::feed(
    std::span<const std::uint8_t> bytes) {
  splitter_.feed(bytes, frames_);
  return interpret<Result>(frames_, decode_board_message);
}

std::vector<HostStreamDecoder::Result> HostStreamDecoder::feed(
    std::span<const std::uint8_t> bytes) {
  splitter_.feed(bytes, frames_);
  return interpret<Result>(frames_, decode_host_message);
}

}  // namespace relay::firmata

// Both Firmata stream decoders (what the board client reads, what the simulated board reads) on
// arbitrary bytes in arbitrary chunks.
//
// Input: a sequence of chunks, each one length byte (0: the rest of the input) then its bytes.
// Every chunk goes to a decoder of each direction with the default sysex limit and with a small
// one. Asserted: chunking changes nothing (the same bytes in one piece give the same results),
// the buffers stay within their bound, every message decoded is encodable and decodes back to
// itself from its encoding alone, every error has a one-line description.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "relay/firmata/board_messages.hpp"
#include "relay/firmata/host_messages.hpp"
#include "relay/firmata/stream_decoder.hpp"
#include "relay/fuzz/byte_reader.hpp"
#include "relay/fuzz/check.hpp"

namespace firmata = relay::firmata;

namespace {

constexpr std::size_t kSmallLimit = 8;

template <typename Result>
bool same(const Result& a, const Result& b) {
  if (a.has_value() != b.has_value()) return false;
  return a.has_value() ? *a == *b : a.error() == b.error();
}

void check_error(const firmata::DecodeError& error) {
  const std::string text = firmata::describe(error);
  RELAY_FUZZ_CHECK(!text.empty());
  RELAY_FUZZ_CHECK(text.find('\n') == std::string::npos);
}

void check_round_trip(const firmata::BoardMessage& message) {
  RELAY_FUZZ_CHECK(firmata::is_encodable(message));
  firmata::BoardStreamDecoder fresh;
  const auto again = fresh.feed(firmata::encode_board_message(message));
  RELAY_FUZZ_CHECK(again.size() == 1);
  RELAY_FUZZ_CHECK(again[0].has_value() && *again[0] == message);
  RELAY_FUZZ_CHECK(!firmata::describe(message).empty());
}

void check_round_trip(const firmata::HostMessage& message) {
  RELAY_FUZZ_CHECK(firmata::is_encodable(message));
  firmata::HostStreamDecoder fresh;
  const auto again = fresh.feed(firmata::encode_host_message(message));
  RELAY_FUZZ_CHECK(again.size() == 1);
  RELAY_FUZZ_CHECK(again[0].has_value() && *again[0] == message);
  RELAY_FUZZ_CHECK(!firmata::describe(message).empty());
}

template <typename Decoder>
struct Lane {
  explicit Lane(std::size_t limit) : limit(limit), chunked(limit) {}

  void feed(std::span<const std::uint8_t> chunk) {
    auto more = chunked.feed(chunk);
    // A sysex id plus its payload, or the two data bytes of a fixed message.
    RELAY_FUZZ_CHECK(chunked.buffered() <= std::max<std::size_t>(limit + 1, 2));
    results.insert(results.end(), more.begin(), more.end());
  }

  void check(std::span<const std::uint8_t> all) {
    Decoder whole(limit);
    const auto reference = whole.feed(all);
    RELAY_FUZZ_CHECK(reference.size() == results.size());
    for (std::size_t i = 0; i < results.size(); ++i) {
      RELAY_FUZZ_CHECK(same(results[i], reference[i]));
      if (results[i].has_value()) {
        check_round_trip(*results[i]);
      } else {
        check_error(results[i].error());
      }
    }
  }

  std::size_t limit;
  Decoder chunked;
  std::vector<typename Decoder::Result> results;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  relay::fuzz::ByteReader in(data, size);
  Lane<firmata::BoardStreamDecoder> board(firmata::kMaxSysexBytes);
  Lane<firmata::BoardStreamDecoder> board_small(kSmallLimit);
  Lane<firmata::HostStreamDecoder> host(firmata::kMaxSysexBytes);
  Lane<firmata::HostStreamDecoder> host_small(kSmallLimit);
  std::vector<std::uint8_t> all;

  while (!in.empty()) {
    const auto length = in.take<std::uint8_t>();
    const std::string chunk = in.take_bytes(length == 0 ? size : length);
    const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(chunk.data()),
                                              chunk.size());
    all.insert(all.end(), bytes.begin(), bytes.end());
    board.feed(bytes);
    board_small.feed(bytes);
    host.feed(bytes);
    host_small.feed(bytes);
  }
  board.check(all);
  board_small.check(all);
  host.check(all);
  host_small.check(all);
  return 0;
}

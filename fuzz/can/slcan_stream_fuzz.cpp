// The host side of the SLCAN byte stream (slcan::Receiver, what SlcanTransport reads through):
// arbitrary adapter bytes in arbitrary chunks, interleaved with lines the host sends.
//
// Input: a sequence of operations, each one byte then its operands:
//   op % 4 == 0: the host sends a line (the next byte picks one of a few real lines),
//   otherwise:   the adapter sends the next (op >> 2) bytes (fewer if the input ends).
// Asserted: chunking changes nothing (the same bytes in one chunk give the same events),
// replies complete the sent lines in order, every BEL answers exactly one line (or is an
// unsolicited error), every '\r' ends exactly one unit, frames are well formed.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "relay/can/slcan_codec.hpp"
#include "relay/can/slcan_receiver.hpp"
#include "relay/fuzz/byte_reader.hpp"
#include "relay/fuzz/check.hpp"

namespace slcan = relay::can::slcan;
using Kind = slcan::ReceiverEvent::Kind;

namespace {

const std::string kHostLines[] = {
    "C\r",
    "S6\r",
    "Z0\r",
    "O\r",
    "V\r",
    "N\r",
    "F\r",
    "t60182B40600006000000\r",
    "t0000\r",
    "r7011\r",
    "T01ABCDEF2AA0B\r",
    "R1FFFFFFF8\r",
};

bool same(const slcan::ReceiverEvent& a, const slcan::ReceiverEvent& b) {
  return a.kind == b.kind && a.frame == b.frame && a.line == b.line &&
         a.description == b.description && a.reply_kind == b.reply_kind;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  relay::fuzz::ByteReader in(data, size);
  slcan::Receiver chunked;
  std::vector<slcan::ReceiverEvent> events;
  std::deque<std::string> sent;  // every line the host sent, in order
  std::string received;          // every byte the adapter sent
  // Where each host line went relative to the adapter bytes: after that many bytes.
  std::vector<std::pair<std::size_t, std::string>> sends;

  while (!in.empty()) {
    const auto op = in.take<std::uint8_t>();
    if (op % 4 == 0) {
      const std::string& line = kHostLines[in.take<std::uint8_t>() % std::size(kHostLines)];
      chunked.expect_reply(line);
      sent.push_back(line);
      sends.emplace_back(received.size(), line);
      continue;
    }
    const std::string chunk = in.take_bytes(op >> 2);
    received += chunk;
    auto more = chunked.feed(chunk);
    RELAY_FUZZ_CHECK(chunked.pending().size() <= slcan::kMaxLineLength);
    events.insert(events.end(), std::make_move_iterator(more.begin()),
                  std::make_move_iterator(more.end()));
  }

  // The same bytes, each split at the points where a host line was sent and nowhere else.
  slcan::Receiver whole;
  std::vector<slcan::ReceiverEvent> reference;
  std::size_t fed = 0;
  for (const auto& [at, line] : sends) {
    auto more = whole.feed(std::string_view(received).substr(fed, at - fed));
    reference.insert(reference.end(), more.begin(), more.end());
    fed = at;
    whole.expect_reply(line);
  }
  auto rest = whole.feed(std::string_view(received).substr(fed));
  reference.insert(reference.end(), rest.begin(), rest.end());
  RELAY_FUZZ_CHECK(reference.size() == events.size());
  for (std::size_t i = 0; i < events.size(); ++i) RELAY_FUZZ_CHECK(same(events[i], reference[i]));

  // Attribution: completions take the sent lines in order, and only as many as were sent.
  std::size_t completed = 0;
  std::size_t bel_answers = 0;
  std::size_t units = 0;  // events that end one terminated unit of the stream
  for (const slcan::ReceiverEvent& event : events) {
    switch (event.kind) {
      case Kind::kAccepted:
      case Kind::kRejected:
        RELAY_FUZZ_CHECK(completed < sent.size());
        RELAY_FUZZ_CHECK(event.line == sent[completed]);
        ++completed;
        if (event.kind == Kind::kRejected) ++bel_answers;
        ++units;
        break;
      case Kind::kUnsolicitedError:
        ++bel_answers;
        ++units;
        break;
      case Kind::kUnsolicitedReply:
        // Replies with nobody waiting only happen once every sent line has its answer.
        RELAY_FUZZ_CHECK(event.line.size() <= slcan::kMaxLineLength);
        ++units;
        break;
      case Kind::kFrame: {
        RELAY_FUZZ_CHECK(slcan::is_encodable(event.frame));
        const auto again = slcan::decode_frame(slcan::encode_frame(event.frame));
        RELAY_FUZZ_CHECK(again.has_value() && again->frame == event.frame);
        ++units;
        break;
      }
      case Kind::kMalformed:
        RELAY_FUZZ_CHECK(!event.description.empty());
        ++units;
        break;
    }
  }
  RELAY_FUZZ_CHECK(completed + chunked.awaiting().size() == sent.size());
  // Every BEL the adapter sent is the answer to one line or an unsolicited error: one dropped
  // would move every later reply onto the wrong line.
  const auto bels = static_cast<std::size_t>(std::count(received.begin(), received.end(), '\a'));
  RELAY_FUZZ_CHECK(bel_answers == bels);
  const auto crs = static_cast<std::size_t>(std::count(received.begin(), received.end(), '\r'));
  RELAY_FUZZ_CHECK(units >= bels + crs);

  const auto given_up = chunked.take_awaiting();
  RELAY_FUZZ_CHECK(chunked.awaiting().empty());
  RELAY_FUZZ_CHECK(completed + given_up.size() == sent.size());
  return 0;
}

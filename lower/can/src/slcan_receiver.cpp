#include "relay/can/slcan_receiver.hpp"

namespace relay::can::slcan {

std::vector<ReceiverEvent> Receiver::feed(std::string_view bytes) {
  std::vector<ReceiverEvent> events;
  for (const Line& line : splitter_.feed(bytes)) handle_line(line, events);
  return events;
}

std::deque<std::string> Receiver::take_awaiting() {
  std::deque<std::string> lines;
  lines.swap(awaiting_);
  return lines;
}

void Receiver::reset() {
  splitter_.reset();
  awaiting_.clear();
}

void Receiver::handle_line(const Line& line, std::vector<ReceiverEvent>& events) {
  const auto reply = parse_adapter_reply(line, mode_);
  if (!reply) {
    ReceiverEvent malformed;
    malformed.kind = ReceiverEvent::Kind::kMalformed;
    malformed.description = describe(reply.error(), line.text);
    events.push_back(std::move(malformed));
    // Stray characters (line noise, an overlong line) before a BEL are worth reporting, but the
    // BEL is still the adapter's answer to one line: dropping it would shift every later reply
    // onto the wrong line until a reply timeout.
    if (line.terminator == kError) complete_oldest(true, AdapterReply::Kind::kError, {}, events);
    return;
  }
  switch (reply->kind) {
    case AdapterReply::Kind::kFrame: {
      ReceiverEvent frame;
      frame.kind = ReceiverEvent::Kind::kFrame;
      frame.frame = reply->frame.frame;
      events.push_back(frame);
      return;
    }
    case AdapterReply::Kind::kError:
      complete_oldest(true, AdapterReply::Kind::kError, {}, events);
      return;
    default:
      complete_oldest(false, reply->kind, line.text, events);
      return;
  }
}

void Receiver::complete_oldest(bool rejected, AdapterReply::Kind kind, std::string_view text,
                               std::vector<ReceiverEvent>& events) {
  ReceiverEvent event;
  event.reply_kind = kind;
  if (awaiting_.empty()) {
    event.kind =
        rejected ? ReceiverEvent::Kind::kUnsolicitedError : ReceiverEvent::Kind::kUnsolicitedReply;
    event.line = std::string(text);
  } else {
    event.kind = rejected ? ReceiverEvent::Kind::kRejected : ReceiverEvent::Kind::kAccepted;
    event.line = std::move(awaiting_.front());
    awaiting_.pop_front();
  }
  events.push_back(std::move(event));
}

}  // namespace relay::can::slcan

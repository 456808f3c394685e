#pragma once

#include <optional>
#include <string>
#include <vector>

#include "relay/lower/command_validator.hpp"

namespace relay::lower {

struct PlannedAck {
  std::int64_t seq = 0;
  AckStatus status = AckStatus::kRejected;
  std::string reason;
};

// What to do with the rows that arrived since the last poll.
struct PollPlan {
  std::optional<AcceptedCommand> execute;  // the newest valid row, if any
  std::vector<PlannedAck> acks;            // one per row, except the executed one (acked after
                                           // it reaches the drives)
  std::int64_t last_seq = 0;               // highest seq seen: never read again
};

// Only the newest valid command runs; older valid ones are superseded by it, invalid ones are
// rejected or expired with their reason. Every row gets exactly one ack.
PollPlan plan_poll(const CommandValidator& validator, const std::vector<Command>& rows_by_seq,
                   std::int64_t last_handled_seq, TimePoint now);

}  // namespace relay::lower

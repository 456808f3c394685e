#pragma once

#include <optional>
#include <string>
#include <vector>

#include "relay/lower/ack_item.hpp"
#include "relay/lower/command_validator.hpp"
#include "relay/lower/fetched_row.hpp"

namespace relay::lower {

struct PlannedAck {
  std::int64_t seq = 0;
  AckStatus status = AckStatus::kRejected;
  std::string reason;
};

// What to do with one fetched batch.
struct BatchPlan {
  std::optional<AcceptedCommand> execute;  // the newest valid row, if any; acked once it ran
  std::vector<PlannedAck> acks;            // each row newer than it (or every row, if none)
  // Every row between the floor and the executed one, whatever it is, read or not.
  std::optional<SupersededRange> superseded;
};

// Newest first: the rows are judged from the newest down until one is valid. That one runs;
// the invalid ones above it are rejected or expired with their reason; everything older than
// it (this batch's rest and every row not read yet) is superseded by it in one range. So a
// backlog of any size costs one row's validation and one statement before the newest command
// reaches the drives. A row that could not be converted is rejected with why.
BatchPlan plan_batch(const CommandValidator& validator, const std::vector<FetchedRow>& newest_first,
                     std::int64_t last_handled_seq, TimePoint now);

}  // namespace relay::lower

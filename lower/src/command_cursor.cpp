#include "relay/lower/command_cursor.hpp"

#include <algorithm>

namespace relay::lower {

void CommandCursor::raise_floor(std::int64_t acked) {
  floor_ = handled_.absorb_into(std::max(floor_, acked));
}

bool CommandCursor::record_batch(const std::vector<FetchedRow>& rows, bool executed, int limit) {
  if (rows.empty() || executed || static_cast<int>(rows.size()) < limit) {
    // Everything above the floor has been read: the newest valid row ran and everything older
    // is superseded, or the batch held every unhandled row there was.
    const std::int64_t top = rows.empty() ? floor_ : rows.front().command.seq;
    floor_ = std::max({floor_, top, handled_.max_hi()});
    handled_.clear();
    return false;
  }
  // The batch was the `limit` newest unhandled rows, so every unhandled row from its oldest up
  // to the newest handled one is handled now.
  const std::int64_t bottom = rows.back().command.seq;
  const std::int64_t top = std::max(rows.front().command.seq, handled_.max_hi());
  handled_.add(bottom, top);
  floor_ = handled_.absorb_into(floor_);
  return !handled_.empty();
}

}  // namespace relay::lower

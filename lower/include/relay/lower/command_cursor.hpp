#pragma once

#include <cstdint>
#include <vector>

#include "relay/lower/fetched_row.hpp"
#include "relay/lower/seq_ranges.hpp"

namespace relay::lower {

// Where the robot is in its command sequence while it reads newest first: every seq at or
// below floor() is handled, and so is every seq in handled() above it. The fetch
// (db::kFetchCommandsSql) reads the newest rows above the floor outside the handled ranges, so
// a batch that holds no valid row is followed by the next older one, and rows committed
// meanwhile above everything are always read first.
class CommandCursor {
 public:
  explicit CommandCursor(std::int64_t floor = 0) : floor_(floor) {}

  std::int64_t floor() const { return floor_; }
  const SeqRanges& handled() const { return handled_; }

  // The database says every seq up to `acked` is acked (at connect, after a restart).
  void raise_floor(std::int64_t acked);

  // Records a fetch of at most `limit` rows (newest first) after its rows were planned:
  // `executed` when one of them is the newest valid row (every row below it is then acked
  // superseded). Returns true when older rows may still be waiting below the handled ones: the
  // batch was full and held no valid row.
  bool record_batch(const std::vector<FetchedRow>& newest_first, bool executed, int limit);

 private:
  std::int64_t floor_;
  SeqRanges handled_;
};

}  // namespace relay::lower

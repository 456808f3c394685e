#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace relay::lower {

struct SeqRange {
  std::int64_t lo = 0;  // inclusive
  std::int64_t hi = 0;  // inclusive
};

// Disjoint, sorted, merged seq ranges: the commands the robot has handled above its floor
// while it reads a backlog newest first. Overlapping and adjacent ranges merge on add(), so
// the set stays as small as the gaps between them.
class SeqRanges {
 public:
  void add(std::int64_t lo, std::int64_t hi);
  void clear() { ranges_.clear(); }
  bool empty() const { return ranges_.empty(); }
  const std::vector<SeqRange>& ranges() const { return ranges_; }
  std::int64_t max_hi() const { return ranges_.empty() ? 0 : ranges_.back().hi; }
  // Drops ranges at or below `floor` and folds a range starting right above it into it;
  // returns the new floor.
  std::int64_t absorb_into(std::int64_t floor);

  // PostgreSQL array literals of the bounds ("{1,5}" and "{3,9}"), parameters $4 and $5 of
  // db::kFetchCommandsSql.
  std::string lo_array() const;
  std::string hi_array() const;

 private:
  std::vector<SeqRange> ranges_;
};

}  // namespace relay::lower

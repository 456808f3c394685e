#include "relay/lower/seq_ranges.hpp"

#include <algorithm>
#include <limits>

#include "relay/db/array_text.hpp"

namespace relay::lower {

namespace {

// a + 1 without overflow, for adjacency tests.
std::int64_t next(std::int64_t a) {
  return a == std::numeric_limits<std::int64_t>::max() ? a : a + 1;
}

}  // namespace

void SeqRanges::add(std::int64_t lo, std::int64_t hi) {
  if (lo > hi) return;
  std::vector<SeqRange> merged;
  merged.reserve(ranges_.size() + 1);
  SeqRange added{lo, hi};
  bool placed = false;
  for (const SeqRange& r : ranges_) {
    if (next(r.hi) < added.lo) {
      merged.push_back(r);
    } else if (next(added.hi) < r.lo) {
      if (!placed) merged.push_back(added);
      placed = true;
      merged.push_back(r);
    } else {
      added.lo = std::min(added.lo, r.lo);
      added.hi = std::max(added.hi, r.hi);
    }
  }
  if (!placed) merged.push_back(added);
  ranges_ = std::move(merged);
}

std::int64_t SeqRanges::absorb_into(std::int64_t floor) {
  std::vector<SeqRange> kept;
  for (const SeqRange& r : ranges_) {
    if (r.hi <= floor) continue;
    if (r.lo <= next(floor)) {
      floor = r.hi;
    } else {
      kept.push_back(r);
    }
  }
  ranges_ = std::move(kept);
  return floor;
}

std::string SeqRanges::lo_array() const {
  db::ArrayText out;
  for (const SeqRange& r : ranges_) out.add(r.lo);
  return out.str();
}

std::string SeqRanges::hi_array() const {
  db::ArrayText out;
  for (const SeqRange& r : ranges_) out.add(r.hi);
  return out.str();
}

}  // namespace relay::lower

#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "relay/expected.hpp"

namespace relay::cell {

// Why a cell computation has no answer. A part that leaves the work volume, a pick point out of
// the arm's reach or a track of one frame are ordinary events in a running cell, so the per-frame
// functions of this library return CellResult rather than throw; only the construction of a
// configuration object (scale, work volume, arm) throws std::invalid_argument.
enum class CellErrorCode : std::uint8_t {
  kNonFinite,            // a NaN or infinite input
  kNotPositive,          // a distance, scale, speed or step that must be > 0
  kZeroLength,           // coincident points: no direction, no scale
  kTooFewSamples,        // a track with fewer than two samples
  kSameTimes,            // every sample of a track has the same time: no velocity
  kBeyondReach,          // farther from the shoulder than link1 + link2
  kInsideReach,          // nearer to the shoulder than |link1 - link2|
  kJointLimits,          // reachable, but every solution violates a joint limit
  kOutsideWorkVolume,    // the part's path never enters the work volume
  kLeavesWorkVolume,     // the part is (or will be) gone before the arm can get there
  kNoReachableSolution,  // the part crosses the work volume where the arm cannot reach it
};

std::string_view to_string(CellErrorCode code);

struct CellError {
  CellErrorCode code = CellErrorCode::kNonFinite;
  std::string message;  // one line with the offending figures, for logs and refusals
};

template <typename T>
using CellResult = Expected<T, CellError>;

// Shorthand for the error return of a CellResult function.
Unexpected<CellError> cell_error(CellErrorCode code, std::string message);

}  // namespace relay::cell

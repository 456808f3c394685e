#include "relay/cell/cell_error.hpp"

#include <utility>

namespace relay::cell {

std::string_view to_string(CellErrorCode code) {
  switch (code) {
    case CellErrorCode::kNonFinite:
      return "non-finite input";
    case CellErrorCode::kNotPositive:
      return "not positive";
    case CellErrorCode::kZeroLength:
      return "zero length";
    case CellErrorCode::kTooFewSamples:
      return "too few samples";
    case CellErrorCode::kSameTimes:
      return "all samples at one time";
    case CellErrorCode::kBeyondReach:
      return "beyond reach";
    case CellErrorCode::kInsideReach:
      return "inside minimum reach";
    case CellErrorCode::kJointLimits:
      return "joint limits";
    case CellErrorCode::kOutsideWorkVolume:
      return "outside work volume";
    case CellErrorCode::kLeavesWorkVolume:
      return "leaves work volume";
    case CellErrorCode::kNoReachableSolution:
      return "no reachable solution";
  }
  return "unknown cell error";
}

Unexpected<CellError> cell_error(CellErrorCode code, std::string message) {
  return Unexpected<CellError>(CellError{code, std::move(message)});
}

}  // namespace relay::cell

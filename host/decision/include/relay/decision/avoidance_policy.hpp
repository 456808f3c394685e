#pragma once

#include <memory>
#include <string_view>

#include "relay/decision/decision.hpp"
#include "relay/decision/range_scan.hpp"

namespace relay::decision {

// One scan in, one movement decision out. Pure: no I/O, no clock, no state between scans, so
// the same scan always yields the same decision and a recorded scan can be re-decided.
class AvoidancePolicy {
 public:
  virtual ~AvoidancePolicy() = default;
  virtual Decision decide(const RangeScan& scan) const = 0;
  virtual std::string_view name() const = 0;
};

enum class PolicyKind {
  kPaper,     // ObstacleAvoidance: the nearest point and the paper's thresholds
  kCorridor,  // CorridorPolicy: every point inside the swept width
};

std::unique_ptr<AvoidancePolicy> make_avoidance_policy(PolicyKind kind,
                                                       const PlatformConfig& platform = {});

}  // namespace relay::decision

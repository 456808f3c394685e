#pragma once

// What the approach policy decides. relay::decision::Decision carries a mode, a speed and a rule
// id but no free text and no twist, so both are wrapped here instead of editing the decision
// library: `decision.explanation.rule` is the stable rule id (fusion.* or obstacle.*), `text` the
// human-readable explanation with the numbers the rule looked at.
#include <optional>
#include <string>

#include "relay/decision/decision.hpp"
#include "relay/perception/target_observation.hpp"
#include "relay/command.hpp"

namespace relay::fusion {

// Stable rule ids of TargetApproachPolicy. Obstacle overrides use "obstacle." + the avoidance
// policy's own rule id (e.g. "obstacle.paper.d2_back").
inline constexpr const char* kRuleTurnToTarget = "fusion.turn_to_target";
inline constexpr const char* kRuleApproachTarget = "fusion.approach_target";
inline constexpr const char* kRuleStopAtTarget = "fusion.stop_at_target";
inline constexpr const char* kRuleNoTarget = "fusion.no_target";
inline constexpr const char* kRuleStaleTarget = "fusion.stale_target";
inline constexpr const char* kObstacleRulePrefix = "obstacle.";

struct ApproachDecision {
  // mode + speed_mps for a mode command; explanation.rule is the rule id above and
  // explanation.obstacle / valid_beams are those of the obstacle decision it started from.
  relay::decision::Decision decision;
  // Set only when twist output is enabled and the target rules chose the motion; then the command
  // to send is this twist and `decision.mode` only names the dominant motion for logs.
  std::optional<relay::Twist> twist;
  std::string text;                     // e.g. "fusion.turn_to_target bearing=12.3deg range=1840mm"
  std::string obstacle_rule;            // the avoidance policy's rule id, always filled
  bool target_used = false;             // a fresh recognized observation decided the motion
  std::optional<double> target_age_ms;  // age of the observation looked at, if any

  const std::string& rule() const { return decision.explanation.rule; }
};

}  // namespace relay::fusion

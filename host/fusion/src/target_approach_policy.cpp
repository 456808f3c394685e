#include "relay/fusion/target_approach_policy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

namespace relay::fusion {
namespace {

using relay::MovementMode;
using relay::decision::Decision;
using relay::perception::TargetObservation;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

void require_non_negative(double value, const char* name) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("TargetApproachPolicy: ") + name +
                                " must be a finite value >= 0, got " + std::to_string(value));
  }
}

std::string describe_target(const TargetObservation& t, double age_ms) {
  char buffer[160];
  if (t.range_mm) {
    std::snprintf(buffer, sizeof buffer, "bearing=%.1fdeg range=%.0fmm (%s) inliers=%d age=%.0fms",
                  t.bearing_deg(), *t.range_mm,
                  std::string(relay::perception::to_string(t.range_source)).c_str(), t.inliers,
                  age_ms);
  } else {
    std::snprintf(buffer, sizeof buffer, "bearing=%.1fdeg range=unknown inliers=%d age=%.0fms",
                  t.bearing_deg(), t.inliers, age_ms);
  }
  return buffer;
}

std::string describe_obstacle(const Decision& obstacle) {
  return "obstacle=" + obstacle.explanation.rule + " (" + std::string(to_string(obstacle.mode)) +
         ")";
}

}  // namespace

TargetApproachPolicy::TargetApproachPolicy(ApproachConfig config) : config_(config) {
  require_non_negative(config_.deadband_deg, "deadband_deg");
  require_non_negative(config_.stop_distance_mm, "stop_distance_mm");
  if (config_.max_observation_age.count() < 0) {
    throw std::invalid_argument("TargetApproachPolicy: max_observation_age must be >= 0, got " +
                                std::to_string(config_.max_observation_age.count()) + " ms");
  }
  require_non_negative(config_.approach_speed_mps, "approach_speed_mps");
  require_non_negative(config_.turn_speed_mps, "turn_speed_mps");
  require_non_negative(config_.max_vx_mps, "max_vx_mps");
  require_non_negative(config_.max_wz_radps, "max_wz_radps");
  require_non_negative(config_.wz_per_bearing_rad, "wz_per_bearing_rad");
  require_non_negative(config_.turn_in_place_deg, "turn_in_place_deg");
  require_non_negative(config_.slow_down_mm, "slow_down_mm");
}

ApproachDecision TargetApproachPolicy::decide(const Decision& obstacle,
                                              const std::optional<TargetObservation>& target,
                                              std::chrono::system_clock::time_point now) const {
  ApproachDecision out;
  out.decision = obstacle;
  out.obstacle_rule = obstacle.explanation.rule;

  std::optional<double> age_ms;
  if (target) {
    age_ms = std::chrono::duration<double, std::milli>(now - target->time).count();
    out.target_age_ms = age_ms;
  }

  // Safety first: anything the laser wants other than "go on" wins, target or not.
  if (obstacle.mode != MovementMode::kForward) {
    out.decision.explanation.rule = kObstacleRulePrefix + obstacle.explanation.rule;
    out.text = out.decision.explanation.rule + " " + obstacle.explanation.to_string();
    if (target && target->recognized)
      out.text += " overrides target " + describe_target(*target, *age_ms);
    return out;
  }
  if (!target || !target->recognized) {
    out.decision.explanation.rule = kRuleNoTarget;
    out.text = std::string(kRuleNoTarget) + " -> " + describe_obstacle(obstacle);
    return out;
  }
  const double max_age_ms =
      std::chrono::duration<double, std::milli>(config_.max_observation_age).count();
  if (std::abs(*age_ms) > max_age_ms) {
    out.decision.explanation.rule = kRuleStaleTarget;
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, " age=%.0fms max=%.0fms -> ", *age_ms, max_age_ms);
    out.text = std::string(kRuleStaleTarget) + buffer + describe_obstacle(obstacle);
    return out;
  }

  out.target_used = true;
  const TargetObservation& t = *target;
  const double bearing_deg = t.bearing_deg();
  const std::string target_text = describe_target(t, *age_ms);
  const bool arrived = t.range_mm && *t.range_mm <= config_.stop_distance_mm;
  const bool off_axis = std::abs(bearing_deg) > config_.deadband_deg;

  Decision& d = out.decision;
  if (arrived) {
    d.mode = MovementMode::kStop;
    d.speed_mps = 0.0;
    d.explanation.rule = kRuleStopAtTarget;
  } else if (off_axis) {
    d.mode = bearing_deg > 0.0 ? MovementMode::kAnticlockwise : MovementMode::kClockwise;
    d.speed_mps = config_.turn_speed_mps;
    d.explanation.rule = kRuleTurnToTarget;
  } else {
    d.mode = MovementMode::kForward;
    d.speed_mps = config_.approach_speed_mps;
    d.explanation.rule = kRuleApproachTarget;
  }
  out.text = d.explanation.rule + " " + target_text + " " + describe_obstacle(obstacle);

  if (config_.twist_output) {
    relay::Twist twist;
    if (!arrived) {
      if (off_axis) {
        twist.wz_radps = std::clamp(config_.wz_per_bearing_rad * t.bearing_rad,
                                    -config_.max_wz_radps, config_.max_wz_radps);
      }
      if (std::abs(bearing_deg) <= config_.turn_in_place_deg) {
        double share = 1.0;
        if (t.range_mm && config_.slow_down_mm > 0.0) {
          share =
              std::clamp((*t.range_mm - config_.stop_distance_mm) / config_.slow_down_mm, 0.0, 1.0);
        }
        twist.vx_mps = config_.max_vx_mps * share;
      }
    }
    out.twist = twist;
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, " twist vx=%.3fmps wz=%.3fradps", twist.vx_mps,
                  twist.wz_radps);
    out.text += buffer;
  }
  return out;
}

}  // namespace relay::fusion

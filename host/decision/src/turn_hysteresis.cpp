#include "relay/decision/turn_hysteresis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace relay::decision {

namespace {

bool is_turn(relay::MovementMode mode) {
  return mode == relay::MovementMode::kAnticlockwise || mode == relay::MovementMode::kClockwise;
}

}  // namespace

TurnHysteresis::TurnHysteresis(PlatformConfig platform, CorridorConfig corridor,
                               TurnHysteresisConfig config)
    : platform_(platform), corridor_(corridor), config_(config), policy_(platform, corridor) {}

std::optional<relay::MovementMode> TurnHysteresis::latched_turn() const {
  if (!latched_) return std::nullopt;
  return latched_->mode;
}

Decision TurnHysteresis::hold(Decision raw) const {
  raw.mode = latched_->mode;
  raw.speed_mps = platform_.speed_mps;
  raw.explanation.rule = latched_->mode == relay::MovementMode::kAnticlockwise
                             ? "corridor.hold_anticlockwise"
                             : "corridor.hold_clockwise";
  return raw;
}

double TurnHysteresis::side_gap_mm(const RangeScan& scan, bool left) const {
  double gap_mm = std::numeric_limits<double>::infinity();
  // The strip the platform moves into: beside it, from its rear to just ahead of its front edge.
  // What lies further ahead is the corridor policy's business, not a sideways collision.
  const double rear_mm = -platform_.length_mm / 2.0;
  const double ahead_mm = platform_.length_mm / 2.0 + config_.side_stop_mm;
  const double half_width_mm = platform_.width_mm / 2.0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!scan.is_valid(i)) continue;
    const ObstaclePoint p =
        locate(platform_, i, static_cast<double>(scan.ranges_mm[i]), scan.angle_rad(i));
    if (p.x_mm < rear_mm || p.x_mm > ahead_mm) continue;
    if (left ? p.y_mm <= half_width_mm : p.y_mm >= -half_width_mm) continue;
    gap_mm = std::min(gap_mm, std::abs(p.y_mm) - half_width_mm);
  }
  return gap_mm;
}

Decision TurnHysteresis::evade(Decision turn, const RangeScan& scan, double time_s) {
  if (config_.evasion == TurnHysteresisConfig::Evasion::kTurn) return turn;
  bool left = latched_->mode == relay::MovementMode::kAnticlockwise;
  bool held = turn.explanation.rule.starts_with("corridor.hold_");
  if (side_gap_mm(scan, left) <= config_.side_stop_mm) {
    // Keeping a direction that runs into something is not hysteresis but a dead end: change
    // sides once, deliberately, if the other one is free.
    if (side_gap_mm(scan, !left) <= config_.side_stop_mm) {
      turn.mode = relay::MovementMode::kStop;
      turn.speed_mps = 0.0;
      turn.explanation.rule = "corridor.side_blocked";
      return turn;
    }
    left = !left;
    held = false;
    latched_ =
        Latch{left ? relay::MovementMode::kAnticlockwise : relay::MovementMode::kClockwise, time_s};
  }
  turn.mode = left ? relay::MovementMode::kLeft : relay::MovementMode::kRight;
  turn.speed_mps = platform_.speed_mps;
  turn.explanation.rule =
      std::string(held ? "corridor.hold_strafe_" : "corridor.strafe_") + (left ? "left" : "right");
  return turn;
}

Decision TurnHysteresis::decide(const RangeScan& scan, double time_s) {
  Decision raw = policy_.decide(scan);
  if (is_turn(raw.mode)) {
    if (!latched_) {
      latched_ = Latch{raw.mode, time_s};
    } else if (raw.mode != latched_->mode) {
      raw = hold(std::move(raw));
    }
    return evade(std::move(raw), scan, time_s);
  }
  if (raw.mode != relay::MovementMode::kForward || !latched_) return raw;

  const double blocking_mm = raw.explanation.obstacle ? raw.explanation.obstacle->d2_mm
                                                      : std::numeric_limits<double>::infinity();
  const bool dwelling = time_s - latched_->since_s < config_.min_dwell_s;
  if (dwelling || blocking_mm <= corridor_.turn_mm + config_.clear_margin_mm) {
    return evade(hold(std::move(raw)), scan, time_s);
  }
  latched_.reset();
  return raw;
}

}  // namespace relay::decision

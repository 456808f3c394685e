#pragma once

#include <optional>

#include "relay/decision/corridor_policy.hpp"

namespace relay::decision {

struct TurnHysteresisConfig {
  // A turn, once begun, goes on until the corridor is clear beyond turn_mm + clear_margin_mm:
  // stopping the turn at exactly the threshold that started it lets a moving obstacle re-enter
  // the corridor one scan later, and the platform dithers.
  double clear_margin_mm = 400.0;
  // A turn lasts at least this long, and its direction is kept while it lasts, whichever side
  // the stateless rule would now prefer.
  double min_dwell_s = 1.0;

  // How the platform gets out of the way. kTurn is the corridor policy's own answer (turn in
  // place towards the freer side). kStrafe uses what Mecanum wheels allow: a sideways move
  // (Table 1 "left" / "right") to the same side, so the heading stays along the corridor and the
  // platform does not end up facing a side wall or the way it came.
  enum class Evasion { kTurn, kStrafe };
  Evasion evasion = Evasion::kTurn;
  // kStrafe only: the sideways move is made only while nothing lies within this distance of the
  // platform's side it moves towards (over its length plus this distance ahead of the front
  // edge); otherwise the other side is tried, then the platform stops and waits. The laser at the
  // front edge sees 135 degrees to each side, enough to cover the platform's flanks.
  double side_stop_mm = 450.0;
};

// The corridor policy with memory of the turn it is making. The stateless CorridorPolicy picks
// the freer side on every scan; in front of an obstacle that moves across the path the freer
// side flips as the obstacle moves, and the platform turns left, right, left... without getting
// anywhere. This wrapper latches the first turn direction:
//   raw decision back or stop             -> passed through (safety first), latch kept
//   raw turn, nothing latched             -> passed through, its direction latched
//   raw turn, a direction latched         -> the latched direction  "corridor.hold_anticlockwise"
//                                                                    / "corridor.hold_clockwise"
//   raw forward, latched, within the dwell
//   time or nearest blocking point at or
//   below turn_mm + clear_margin_mm       -> the latched direction  (same hold rules)
//   raw forward otherwise                 -> passed through, latch released
// With Evasion::kStrafe every turn above becomes the sideways move to the same side
// ("corridor.strafe_left" / "corridor.strafe_right", held: "corridor.hold_strafe_left" / ...).
// When the latched side is not free the latch moves to the other side (a deliberate change,
// not dithering); when neither is, the platform stops ("corridor.side_blocked") and waits.
// The paper's rule (ObstacleAvoidance) stays stateless, exactly as published.
class TurnHysteresis {
 public:
  explicit TurnHysteresis(PlatformConfig platform = {}, CorridorConfig corridor = {},
                          TurnHysteresisConfig config = {});

  // time_s: any monotonic clock in seconds (scan time, simulation time); it only has to grow.
  Decision decide(const RangeScan& scan, double time_s);
  void reset() { latched_.reset(); }
  // The turn being held, if any (kAnticlockwise or kClockwise).
  std::optional<relay::MovementMode> latched_turn() const;

  const CorridorPolicy& policy() const { return policy_; }

 private:
  struct Latch {
    relay::MovementMode mode;
    double since_s;
  };
  Decision hold(Decision raw) const;
  Decision evade(Decision turn, const RangeScan& scan, double time_s);
  // Nearest valid return beside the platform on the left (or right), from its side edge, mm.
  double side_gap_mm(const RangeScan& scan, bool left) const;

  PlatformConfig platform_;
  CorridorConfig corridor_;
  TurnHysteresisConfig config_;
  CorridorPolicy policy_;
  std::optional<Latch> latched_;
};

}  // namespace relay::decision

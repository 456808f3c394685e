#pragma once

#include <chrono>

namespace relay::sim_firmata {

using Clock = std::chrono::steady_clock;

// A hobby servo's horn: from where it is when commanded, toward the commanded angle at a constant
// speed, then still. Times before the last command answer with the angle at that command (the
// model keeps no history).
class ServoMotion {
 public:
  // speed_deg_s > 0; infinity makes every move instantaneous.
  ServoMotion(double angle_deg, double speed_deg_s, Clock::time_point at);

  void command(double target_deg, Clock::time_point at);
  // Where the horn stops if it is told nothing more: the current angle becomes the target.
  void hold(Clock::time_point at) { command(angle_deg(at), at); }

  double angle_deg(Clock::time_point at) const;
  double target_deg() const { return target_deg_; }
  Clock::time_point commanded_at() const { return start_at_; }
  // The first instant at which angle_deg() is the target.
  Clock::time_point arrival_at() const;
  double speed_deg_s() const { return speed_deg_s_; }

 private:
  double start_deg_;
  double target_deg_;
  double speed_deg_s_;
  Clock::time_point start_at_;
};

}  // namespace relay::sim_firmata

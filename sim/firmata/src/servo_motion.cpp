#include "relay/sim_firmata/servo_motion.hpp"

#include <cmath>
#include <stdexcept>

namespace relay::sim_firmata {

ServoMotion::ServoMotion(double angle_deg, double speed_deg_s, Clock::time_point at)
    : start_deg_(angle_deg), target_deg_(angle_deg), speed_deg_s_(speed_deg_s), start_at_(at) {
  if (!(speed_deg_s > 0.0)) throw std::invalid_argument("servo speed must be positive");
}

void ServoMotion::command(double target_deg, Clock::time_point at) {
  start_deg_ = angle_deg(at);
  target_deg_ = target_deg;
  start_at_ = at;
}

double ServoMotion::angle_deg(Clock::time_point at) const {
  if (at <= start_at_) return start_deg_;
  // Decided on the clock, not on the travelled distance, so that the arrival instant is exact.
  if (at >= arrival_at()) return target_deg_;
  const double elapsed_s = std::chrono::duration<double>(at - start_at_).count();
  const double distance_deg = target_deg_ - start_deg_;
  const double travel_deg = speed_deg_s_ * elapsed_s;
  if (std::abs(distance_deg) <= travel_deg) return target_deg_;
  return start_deg_ + std::copysign(travel_deg, distance_deg);
}

Clock::time_point ServoMotion::arrival_at() const {
  const double distance_deg = std::abs(target_deg_ - start_deg_);
  if (distance_deg == 0.0 || std::isinf(speed_deg_s_)) return start_at_;
  return start_at_ + std::chrono::ceil<Clock::duration>(
                         std::chrono::duration<double>(distance_deg / speed_deg_s_));
}

}  // namespace relay::sim_firmata

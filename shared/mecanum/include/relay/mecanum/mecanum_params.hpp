#pragma once

namespace relay::mecanum {

// Geometry and drive-train limits of the four-wheel Mecanum platform. The defaults are the
// platform of the mobile-robot paper: 150 mm wheels, 550 mm axle spacing (front to rear),
// 450 mm wheel spacing (left to right), 16:1 gearboxes and 0-2000 rev/min motors.
struct MecanumParams {
  double wheel_diameter_m = 0.150;
  double wheelbase_m = 0.550;    // front axle to rear axle
  double track_width_m = 0.450;  // left wheel centre to right wheel centre
  double gear_ratio = 16.0;      // motor revolutions per wheel revolution
  double max_motor_rpm = 2000.0;

  double wheel_radius_m() const { return wheel_diameter_m / 2.0; }
  // lx + ly: the lever arm that turns body yaw rate into roller-direction wheel speed.
  double rotation_lever_m() const { return (wheelbase_m + track_width_m) / 2.0; }
};

// Throws std::invalid_argument naming the offending field when a value is not finite or not
// strictly positive: a zero wheel radius or gear ratio would turn every speed into inf.
void validate(const MecanumParams& params);

}  // namespace relay::mecanum

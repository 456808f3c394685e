#include "relay/laser/laser_scan.hpp"

#include <numbers>

namespace relay::laser {

double SensorParameters::angle_rad(double step) const {
  return (step - front_step) * 2.0 * std::numbers::pi / angular_resolution;
}

}  // namespace relay::laser

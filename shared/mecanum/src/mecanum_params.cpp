#include "relay/mecanum/mecanum_params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace relay::mecanum {
namespace {

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("MecanumParams.") + name +
                                " must be finite and > 0, got " + std::to_string(value));
  }
}

}  // namespace

void validate(const MecanumParams& params) {
  require_positive(params.wheel_diameter_m, "wheel_diameter_m");
  require_positive(params.wheelbase_m, "wheelbase_m");
  require_positive(params.track_width_m, "track_width_m");
  require_positive(params.gear_ratio, "gear_ratio");
  require_positive(params.max_motor_rpm, "max_motor_rpm");
}

}  // namespace relay::mecanum

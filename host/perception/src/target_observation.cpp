#include "relay/perception/target_observation.hpp"

#include <numbers>

namespace relay::perception {

std::string_view to_string(RangeSource source) {
  switch (source) {
    case RangeSource::kNone:
      return "none";
    case RangeSource::kDepth:
      return "depth";
    case RangeSource::kTemplateSize:
      return "template_size";
  }
  return "unknown";
}

double TargetObservation::bearing_deg() const {
  return bearing_rad * 180.0 / std::numbers::pi;
}

}  // namespace relay::perception

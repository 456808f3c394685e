#include "relay/perception/detection.hpp"

#include <nlohmann/json.hpp>

namespace relay::perception {

std::string_view to_string(DetectionKind kind) {
  switch (kind) {
    case DetectionKind::kTarget:
      return "target";
    case DetectionKind::kMoving:
      return "moving";
    case DetectionKind::kObstacle:
      return "obstacle";
    case DetectionKind::kGrasp:
      return "grasp";
  }
  return "unknown";
}

std::optional<DetectionKind> parse_detection_kind(std::string_view text) {
  for (DetectionKind k : {DetectionKind::kTarget, DetectionKind::kMoving, DetectionKind::kObstacle,
                          DetectionKind::kGrasp}) {
    if (to_string(k) == text) return k;
  }
  return std::nullopt;
}

void to_json(nlohmann::json& j, const Detection& d) {
  nlohmann::json corners = nlohmann::json::array();
  for (const PointPx& p : d.corners) corners.push_back({p.x_px, p.y_px});
  j = nlohmann::json{
      {"frame_seq", d.frame_seq},
      {"time_ns",
       std::chrono::duration_cast<std::chrono::nanoseconds>(d.time.time_since_epoch()).count()},
      {"kind", std::string(to_string(d.kind))},
      {"x_px", d.x_px},
      {"y_px", d.y_px},
      {"w_px", d.w_px},
      {"h_px", d.h_px},
      {"corners_px", corners},
      {"score", d.score},
      {"inliers", d.inliers},
  };
}

}  // namespace relay::perception

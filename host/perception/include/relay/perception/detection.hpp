#pragma once

// What perception reports per frame. Plain data without OpenCV types so the consumer (the
// database layer) does not need OpenCV.
#include <array>
#include <chrono>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace relay::perception {

enum class DetectionKind {
  kTarget,    // template recognized: box = window of attention, corners = projected template
  kMoving,    // GMM foreground blob
  kObstacle,  // dynamic obstacle from successive background images
  kGrasp,     // chosen grasp bin: box = bin bounds, corners = projected bin, center = grasp point
};

std::string_view to_string(DetectionKind kind);
std::optional<DetectionKind> parse_detection_kind(std::string_view text);

struct PointPx {
  float x_px = 0.f;
  float y_px = 0.f;
};

struct Detection {
  std::uint64_t frame_seq = 0;
  std::chrono::system_clock::time_point time{};
  DetectionKind kind = DetectionKind::kMoving;
  int x_px = 0;
  int y_px = 0;
  int w_px = 0;
  int h_px = 0;
  // Target: projected template corners (top-left, top-right, bottom-right, bottom-left).
  // Grasp: projected bin corners. Moving / obstacle: the box corners.
  std::array<PointPx, 4> corners{};
  // Target: inlier share of ratio-test matches. Grasp: bin ratio. Moving / obstacle: area share
  // of the box that is foreground.
  float score = 0.f;
  // RANSAC inliers (target) or inliers in the bin (grasp); 0 otherwise.
  int inliers = 0;
};

void to_json(nlohmann::json& j, const Detection& d);

}  // namespace relay::perception

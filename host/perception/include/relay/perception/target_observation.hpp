#pragma once

// Where the recognized target is, as the approach policy needs it: a bearing and a range in the
// camera's REP-103 frame. Plain data without OpenCV types, like Detection.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>

#include "relay/perception/detection.hpp"

namespace relay::perception {

enum class RangeSource {
  kNone,          // neither a usable depth image nor a known template width
  kDepth,         // median of the depth image inside the projected template
  kTemplateSize,  // pinhole: focal length * physical width / apparent width
};

std::string_view to_string(RangeSource source);

struct TargetObservation {
  std::uint64_t frame_seq = 0;
  std::chrono::system_clock::time_point time{};  // capture time of the frame
  bool recognized = false;
  // The rest is meaningful only when recognized.
  PointPx center{};  // template centre projected into the image
  // Horizontal angle of the centre from the optical axis, REP-103: positive = left.
  double bearing_rad = 0.0;
  std::optional<double> range_mm;  // the range the policy should use, from range_source
  RangeSource range_source = RangeSource::kNone;
  // Both estimates when available, so they can be compared (or averaged) downstream.
  std::optional<double> depth_range_mm;
  std::optional<double> size_range_mm;
  int depth_samples = 0;           // valid depth pixels inside the quadrilateral
  double apparent_width_px = 0.0;  // template width in the image, after foreshortening correction
  int inliers = 0;                 // RANSAC inliers
  double confidence = 0.0;         // inlier share of the ratio-test matches, 0..1

  double bearing_deg() const;
};

}  // namespace relay::perception

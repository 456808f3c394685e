#pragma once

// Detection overlays for humans: motion blobs (blue), window of attention (yellow), projected
// target corners (green), RANSAC inliers (red), dynamic obstacles (magenta), grasp bins and point
// (white).
#include <opencv2/core.hpp>
#include <string>

#include "relay/perception/perception_pipeline.hpp"

namespace relay::perception {

cv::Mat draw_overlay(const cv::Mat& frame, const FrameReport& report);

// Writes draw_overlay() as PNG; throws std::runtime_error when the file cannot be written.
void write_overlay_png(const std::string& path, const cv::Mat& frame, const FrameReport& report);

}  // namespace relay::perception

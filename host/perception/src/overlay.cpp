#include "relay/perception/overlay.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::perception {
namespace {

void draw_quad(cv::Mat& img, const std::array<cv::Point2f, 4>& q, const cv::Scalar& color,
               int thickness) {
  for (int i = 0; i < 4; ++i) {
    cv::line(img, q[i], q[(i + 1) % 4], color, thickness, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat draw_overlay(const cv::Mat& frame, const FrameReport& report) {
  cv::Mat img;
  if (frame.channels() == 1) {
    cv::cvtColor(frame, img, cv::COLOR_GRAY2BGR);
  } else {
    img = frame.clone();
  }
  const cv::Scalar blue(255, 128, 0), yellow(0, 255, 255), green(0, 220, 0), red(0, 0, 255),
      magenta(255, 0, 255), white(255, 255, 255);
  if (report.motion) {
    for (const MotionBlob& b : report.motion->blobs) cv::rectangle(img, b.box, blue, 1);
  }
  if (report.obstacles) {
    for (const MotionBlob& b : report.obstacles->obstacles) cv::rectangle(img, b.box, magenta, 2);
  }
  const Recognition& r = report.track.recognition;
  if (!report.track.search_region.empty() && report.track.mode != SearchMode::kFullFrame) {
    cv::rectangle(img, report.track.search_region, cv::Scalar(0, 160, 160), 1);
  }
  for (std::size_t i = 0; i < r.matches.size(); ++i) {
    if (i < r.inlier_mask.size() && r.inlier_mask[i]) {
      const int t = r.matches[i].trainIdx;
      if (t >= 0 && t < static_cast<int>(r.scene_points.size())) {
        cv::circle(img, r.scene_points[t].pt, 3, red, 1, cv::LINE_AA);
      }
    }
  }
  if (r.recognized) {
    cv::rectangle(img, r.window, yellow, 1);
    draw_quad(img, r.corners, green, 2);
  }
  if (report.grasp) {
    for (const GraspBin& bin : report.grasp->bins) draw_quad(img, bin.corners, white, 1);
    cv::circle(img, report.grasp->grasp_point, 8, white, 2, cv::LINE_AA);
  }
  const std::string text =
      "seq " + std::to_string(report.frame_seq) + "  " +
      (r.recognized ? "target inliers " + std::to_string(r.inliers) : "target: " + r.reject_reason);
  cv::putText(img, text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, white, 1, cv::LINE_AA);
  return img;
}

void write_overlay_png(const std::string& path, const cv::Mat& frame, const FrameReport& report) {
  if (!cv::imwrite(path, draw_overlay(frame, report))) {
    throw std::runtime_error("cannot write overlay '" + path + "'");
  }
}

}  // namespace relay::perception

#include "relay/perception/target_recognizer.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "relay/perception/surf.hpp"

namespace relay::perception {

std::string check_homography(const cv::Matx33d& H_in, cv::Size template_size, double min_scale,
                             double max_scale, std::array<cv::Point2f, 4>* corners_out) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(H_in.val[i])) return "homography not finite";
  }
  if (std::abs(H_in(2, 2)) < 1e-12) return "homography h22 is zero";
  const cv::Matx33d H = H_in * (1.0 / H_in(2, 2));
  const double det = H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0);
  if (!(det >= min_scale * min_scale && det <= max_scale * max_scale)) {
    return "affine determinant " + std::to_string(det) + " out of bounds";
  }
  const float w = static_cast<float>(template_size.width);
  const float h = static_cast<float>(template_size.height);
  const std::array<cv::Point2f, 4> src{{{0.f, 0.f}, {w, 0.f}, {w, h}, {0.f, h}}};
  std::array<cv::Point2f, 4> dst{};
  for (int i = 0; i < 4; ++i) {
    const double x = src[i].x, y = src[i].y;
    const double z = H(2, 0) * x + H(2, 1) * y + H(2, 2);
    if (z <= 1e-6) return "template corner behind the camera";
    dst[i] = cv::Point2f(static_cast<float>((H(0, 0) * x + H(0, 1) * y + H(0, 2)) / z),
                         static_cast<float>((H(1, 0) * x + H(1, 1) * y + H(1, 2)) / z));
  }
  const std::vector<cv::Point2f> quad(dst.begin(), dst.end());
  if (!cv::isContourConvex(quad)) return "projected quadrilateral not convex";
  const double area = std::abs(cv::contourArea(quad));
  const double scale = std::sqrt(area / (static_cast<double>(w) * h));
  if (!(scale >= min_scale && scale <= max_scale)) {
    return "scale " + std::to_string(scale) + " out of bounds";
  }
  if (corners_out != nullptr) *corners_out = dst;
  return {};
}

TargetRecognizer::TargetRecognizer(const cv::Mat& template_image, RecognizerConfig config,
                                   cv::Ptr<cv::Feature2D> features)
    : config_(std::move(config)),
      features_(features ? features : cv::Ptr<cv::Feature2D>(Surf::create())) {
  if (template_image.empty()) throw std::invalid_argument("TargetRecognizer: empty template");
  if (config_.window_max_keypoints < 0) {
    throw std::invalid_argument("TargetRecognizer: window_max_keypoints must be >= 0 (0: all)");
  }
  if (config_.min_inliers < 4) {
    throw std::invalid_argument("TargetRecognizer: min_inliers must be >= 4 for a homography");
  }
  if (!(config_.matching.ratio > 0.0 && config_.matching.ratio <= 1.0)) {
    throw std::invalid_argument("TargetRecognizer: ratio must be in (0, 1]");
  }
  if (!(config_.min_scale > 0.0 && config_.max_scale > config_.min_scale)) {
    throw std::invalid_argument("TargetRecognizer: need 0 < min_scale < max_scale");
  }
  template_size_ = template_image.size();
  features_->detectAndCompute(template_image, cv::noArray(), template_features_.keypoints,
                              template_features_.descriptors);
  if (static_cast<int>(template_features_.size()) < config_.min_inliers) {
    throw std::invalid_argument("TargetRecognizer: template has " +
                                std::to_string(template_features_.size()) +
                                " features, fewer than min_inliers");
  }
}

FeatureSet TargetRecognizer::extract(const cv::Mat& image, const cv::Rect& roi_in,
                                     const cv::Mat& mask) const {
  FeatureSet out;
  if (image.empty()) return out;
  const cv::Rect full(0, 0, image.cols, image.rows);
  const cv::Rect roi = roi_in.empty() ? full : (roi_in & full);
  if (roi.empty()) return out;
  if (!mask.empty() && mask.size() != image.size()) {
    throw std::invalid_argument("TargetRecognizer::extract: mask size differs from the image");
  }
  if (auto* surf = dynamic_cast<Surf*>(features_.get()); surf != nullptr && roi != full) {
    // Our SURF searches the ROI in place: its filters and descriptors see the pixels around the
    // window instead of a cropped border, and only the ROI's responses are computed.
    if (mask.empty()) {
      surf->detect_and_compute_in(image, roi, out.keypoints, out.descriptors,
                                  config_.window_max_keypoints);
    } else {
      cv::Mat roi_mask = cv::Mat::zeros(mask.size(), CV_8U);
      mask(roi).copyTo(roi_mask(roi));
      surf->detectAndCompute(image, roi_mask, out.keypoints, out.descriptors);
    }
    return out;
  }
  const cv::Mat crop = image(roi);
  const cv::Mat crop_mask = mask.empty() ? cv::Mat() : mask(roi);
  features_->detectAndCompute(crop, crop_mask, out.keypoints, out.descriptors);
  if (roi != full) {
    const cv::Point2f offset(static_cast<float>(roi.x), static_cast<float>(roi.y));
    for (cv::KeyPoint& kp : out.keypoints) kp.pt += offset;
  }
  return out;
}

Recognition TargetRecognizer::recognize(const cv::Mat& scene) const {
  if (scene.empty()) {
    Recognition r;
    r.reject_reason = "empty scene";
    return r;
  }
  return recognize(extract(scene), scene.size());
}

Recognition TargetRecognizer::recognize(const FeatureSet& scene, cv::Size scene_size) const {
  Recognition r;
  r.scene_keypoints = static_cast<int>(scene.size());
  r.scene_points = scene.keypoints;
  r.matches = ratio_match(template_features_, scene, config_.matching);
  r.matches_before_ransac = static_cast<int>(r.matches.size());
  if (r.matches_before_ransac < std::max(4, config_.min_inliers)) {
    r.reject_reason = "only " + std::to_string(r.matches_before_ransac) + " matches";
    r.inlier_mask.assign(r.matches.size(), 0);
    return r;
  }
  std::vector<cv::Point2f> src, dst;
  src.reserve(r.matches.size());
  dst.reserve(r.matches.size());
  for (const cv::DMatch& m : r.matches) {
    src.push_back(template_features_.keypoints[m.queryIdx].pt);
    dst.push_back(scene.keypoints[m.trainIdx].pt);
  }
  cv::Mat inliers;
  const cv::Mat H =
      cv::findHomography(src, dst, config_.homography_method, config_.reprojection_threshold_px,
                         inliers, config_.max_iterations, config_.confidence);
  r.inlier_mask.assign(r.matches.size(), 0);
  if (H.empty()) {
    r.reject_reason = "no homography found";
    return r;
  }
  for (int i = 0; i < inliers.rows; ++i) r.inlier_mask[i] = inliers.at<uchar>(i) ? 1 : 0;
  r.inliers = cv::countNonZero(inliers);
  r.homography = cv::Matx33d(H);
  const std::string why = check_homography(r.homography, template_size_, config_.min_scale,
                                           config_.max_scale, &r.corners);
  if (!why.empty()) {
    r.reject_reason = why;
    return r;
  }
  const std::vector<cv::Point2f> quad(r.corners.begin(), r.corners.end());
  r.window = cv::boundingRect(quad) & cv::Rect(0, 0, scene_size.width, scene_size.height);
  if (r.inliers < config_.min_inliers) {
    r.reject_reason = "only " + std::to_string(r.inliers) + " inliers";
    return r;
  }
  if (r.window.empty()) {
    r.reject_reason = "target outside the frame";
    return r;
  }
  r.recognized = true;
  return r;
}

}  // namespace relay::perception

#include "relay/perception/grasp_bin_selector.hpp"

#include <algorithm>
#include <stdexcept>

namespace relay::perception {

GraspBinSelector::GraspBinSelector(cv::Size template_size,
                                   const std::vector<cv::KeyPoint>& template_keypoints,
                                   int bin_count)
    : template_size_(template_size), along_x_(template_size.width >= template_size.height) {
  if (bin_count < 1) throw std::invalid_argument("GraspBinSelector: bin_count must be >= 1");
  if (template_size.empty()) throw std::invalid_argument("GraspBinSelector: empty template size");
  const float w = static_cast<float>(template_size.width);
  const float h = static_cast<float>(template_size.height);
  for (int b = 0; b < bin_count; ++b) {
    if (along_x_) {
      const float bw = w / static_cast<float>(bin_count);
      rects_.emplace_back(bw * static_cast<float>(b), 0.f, bw, h);
    } else {
      const float bh = h / static_cast<float>(bin_count);
      rects_.emplace_back(0.f, bh * static_cast<float>(b), w, bh);
    }
  }
  counts_.assign(bin_count, 0);
  keypoint_bin_.reserve(template_keypoints.size());
  for (const cv::KeyPoint& kp : template_keypoints) {
    const int b = bin_of(kp.pt);
    keypoint_bin_.push_back(b);
    if (b >= 0) ++counts_[b];
  }
}

int GraspBinSelector::bin_of(const cv::Point2f& p) const {
  const int n = static_cast<int>(rects_.size());
  const float extent = static_cast<float>(along_x_ ? template_size_.width : template_size_.height);
  const float coord = along_x_ ? p.x : p.y;
  if (coord < 0.f || coord > extent) return -1;
  return std::clamp(static_cast<int>(coord / extent * static_cast<float>(n)), 0, n - 1);
}

std::optional<GraspChoice> GraspBinSelector::select(const Recognition& recognition) const {
  if (!recognition.recognized) return std::nullopt;
  GraspChoice choice;
  std::vector<int> inliers(rects_.size(), 0);
  for (std::size_t i = 0; i < recognition.matches.size(); ++i) {
    if (i >= recognition.inlier_mask.size() || !recognition.inlier_mask[i]) continue;
    const int q = recognition.matches[i].queryIdx;
    if (q < 0 || q >= static_cast<int>(keypoint_bin_.size())) continue;
    const int b = keypoint_bin_[q];
    if (b >= 0) ++inliers[b];
  }
  const cv::Matx33d& H = recognition.homography;
  for (std::size_t b = 0; b < rects_.size(); ++b) {
    GraspBin bin;
    bin.index = static_cast<int>(b);
    bin.template_rect = rects_[b];
    bin.template_keypoints = counts_[b];
    bin.inliers = inliers[b];
    bin.ratio = counts_[b] > 0 ? static_cast<double>(inliers[b]) / counts_[b] : 0.0;
    const cv::Rect2f& r = rects_[b];
    std::vector<cv::Point2f> pts{r.tl(),
                                 {r.x + r.width, r.y},
                                 r.br(),
                                 {r.x, r.y + r.height},
                                 {r.x + r.width / 2.f, r.y + r.height / 2.f}};
    std::vector<cv::Point2f> projected;
    cv::perspectiveTransform(pts, projected, H);
    for (int k = 0; k < 4; ++k) bin.corners[k] = projected[k];
    bin.center = projected[4];
    choice.bins.push_back(bin);
  }
  // Highest ratio wins; on a tie the bin with more inliers (better supported estimate).
  for (std::size_t b = 0; b < choice.bins.size(); ++b) {
    if (choice.best < 0) {
      choice.best = static_cast<int>(b);
      continue;
    }
    const GraspBin& cur = choice.bins[b];
    const GraspBin& best = choice.bins[choice.best];
    if (cur.ratio > best.ratio || (cur.ratio == best.ratio && cur.inliers > best.inliers)) {
      choice.best = static_cast<int>(b);
    }
  }
  choice.grasp_point = choice.bins[choice.best].center;
  return choice;
}

}  // namespace relay::perception

#include "relay/perception/feature_matching.hpp"

#include <limits>
#include <opencv2/core/hal/hal.hpp>
#include <stdexcept>

namespace relay::perception {
namespace {

inline float l2_squared(const float* a, const float* b, int n) {
  float s0 = 0.f, s1 = 0.f, s2 = 0.f, s3 = 0.f;
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const float d0 = a[k] - b[k], d1 = a[k + 1] - b[k + 1];
    const float d2 = a[k + 2] - b[k + 2], d3 = a[k + 3] - b[k + 3];
    s0 += d0 * d0;
    s1 += d1 * d1;
    s2 += d2 * d2;
    s3 += d3 * d3;
  }
  for (; k < n; ++k) {
    const float d = a[k] - b[k];
    s0 += d * d;
  }
  return (s0 + s1) + (s2 + s3);
}

}  // namespace

std::vector<cv::DMatch> ratio_match(const FeatureSet& query, const FeatureSet& train,
                                    const RatioMatchConfig& config) {
  std::vector<cv::DMatch> matches;
  if (query.empty() || train.empty() || query.descriptors.empty() || train.descriptors.empty()) {
    return matches;
  }
  const cv::Mat& qd = query.descriptors;
  const cv::Mat& td = train.descriptors;
  if (qd.type() != td.type() || qd.cols != td.cols) {
    throw std::invalid_argument("ratio_match: descriptor types or widths differ");
  }
  if (qd.type() != CV_32F && qd.type() != CV_8U) {
    throw std::invalid_argument("ratio_match: descriptors must be CV_32F or CV_8U");
  }
  if (static_cast<std::size_t>(qd.rows) != query.size() ||
      static_cast<std::size_t>(td.rows) != train.size()) {
    throw std::invalid_argument("ratio_match: descriptor rows do not match keypoint count");
  }
  const bool is_float = qd.type() == CV_32F;
  // Squared distances for L2, plain distances for Hamming.
  const double ratio_cmp = is_float ? config.ratio * config.ratio : config.ratio;

  std::vector<cv::DMatch> best(query.size(), cv::DMatch(-1, -1, 0.f));
  cv::parallel_for_(cv::Range(0, qd.rows), [&](const cv::Range& range) {
    for (int q = range.start; q < range.end; ++q) {
      const int q_sign = query.keypoints[q].class_id;
      float d1 = std::numeric_limits<float>::max();
      float d2 = std::numeric_limits<float>::max();
      int i1 = -1;
      for (int t = 0; t < td.rows; ++t) {
        if (config.same_laplacian_sign && train.keypoints[t].class_id != q_sign) continue;
        const float d = is_float ? l2_squared(qd.ptr<float>(q), td.ptr<float>(t), qd.cols)
                                 : static_cast<float>(cv::hal::normHamming(
                                       qd.ptr<uchar>(q), td.ptr<uchar>(t), qd.cols));
        if (d < d1) {
          d2 = d1;
          d1 = d;
          i1 = t;
        } else if (d < d2) {
          d2 = d;
        }
      }
      // A single candidate gives no second neighbour to compare with: not distinctive enough.
      if (i1 < 0 || d2 == std::numeric_limits<float>::max()) continue;
      if (d1 < ratio_cmp * d2) {
        best[q] = cv::DMatch(q, i1, is_float ? std::sqrt(d1) : d1);
      }
    }
  });
  for (const cv::DMatch& m : best) {
    if (m.queryIdx >= 0) matches.push_back(m);
  }
  return matches;
}

}  // namespace relay::perception

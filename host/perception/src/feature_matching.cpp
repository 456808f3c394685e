#include "relay/perception/feature_matching.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <opencv2/core/hal/hal.hpp>
#include <stdexcept>
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define RELAY_MATCH_AVX2 1
#endif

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

#ifdef RELAY_MATCH_AVX2
// The build targets baseline x86-64; this kernel is compiled for AVX2 + FMA and chosen at run time.
__attribute__((target("avx2,fma"))) float l2_squared_avx2(const float* a, const float* b, int n) {
  __m256 s0 = _mm256_setzero_ps(), s1 = _mm256_setzero_ps();
  int k = 0;
  for (; k + 16 <= n; k += 16) {
    const __m256 d0 = _mm256_sub_ps(_mm256_loadu_ps(a + k), _mm256_loadu_ps(b + k));
    const __m256 d1 = _mm256_sub_ps(_mm256_loadu_ps(a + k + 8), _mm256_loadu_ps(b + k + 8));
    s0 = _mm256_fmadd_ps(d0, d0, s0);
    s1 = _mm256_fmadd_ps(d1, d1, s1);
  }
  const __m256 s = _mm256_add_ps(s0, s1);
  const __m128 h = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps(s, 1));
  const __m128 q = _mm_add_ps(h, _mm_movehl_ps(h, h));
  float out = _mm_cvtss_f32(_mm_add_ss(q, _mm_shuffle_ps(q, q, 1)));
  for (; k < n; ++k) {
    const float d = a[k] - b[k];
    out += d * d;
  }
  return out;
}

bool have_avx2_fma() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes;
}
#endif

using L2Fn = float (*)(const float*, const float*, int);

L2Fn pick_l2() {
#ifdef RELAY_MATCH_AVX2
  if (have_avx2_fma()) return l2_squared_avx2;
#endif
  return l2_squared;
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

  // Train rows grouped by Laplacian sign (when matching within signs), so the inner loop runs over
  // one contiguous list without a per-pair test.
  std::vector<int> order(td.rows);
  for (int t = 0; t < td.rows; ++t) order[t] = t;
  std::array<std::pair<int, int>, 2> sign_range{{{0, td.rows}, {0, td.rows}}};
  if (config.same_laplacian_sign) {
    std::stable_partition(order.begin(), order.end(),
                          [&](int t) { return train.keypoints[t].class_id != 1; });
    const int split =
        static_cast<int>(std::count_if(train.keypoints.begin(), train.keypoints.end(),
                                       [](const cv::KeyPoint& k) { return k.class_id != 1; }));
    sign_range = {{{0, split}, {split, td.rows}}};
  }
  const L2Fn l2 = pick_l2();
  std::vector<cv::DMatch> best(query.size(), cv::DMatch(-1, -1, 0.f));
  cv::parallel_for_(cv::Range(0, qd.rows), [&](const cv::Range& range) {
    for (int q = range.start; q < range.end; ++q) {
      const auto [t0, t1] = config.same_laplacian_sign
                                ? sign_range[query.keypoints[q].class_id == 1 ? 1 : 0]
                                : sign_range[0];
      float d1 = std::numeric_limits<float>::max();
      float d2 = std::numeric_limits<float>::max();
      int i1 = -1;
      for (int k = t0; k < t1; ++k) {
        const int t = order[k];
        const float d = is_float ? l2(qd.ptr<float>(q), td.ptr<float>(t), qd.cols)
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

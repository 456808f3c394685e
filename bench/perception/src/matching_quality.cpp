#include "matching_quality.hpp"

#include <algorithm>
#include <array>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "bench_common.hpp"
#include "relay/perception/feature_matching.hpp"
#include "relay/perception/target_recognizer.hpp"

namespace relay::bench::perception_bench {

using namespace relay::perception;

std::vector<GrafRow> bench_graf(const GrafPair& graf, cv::Ptr<cv::Feature2D> features,
                                const std::string& name, bool same_sign) {
  const cv::Mat& g1 = graf.g1;
  const cv::Mat& g3 = graf.g3;
  const cv::Mat& H = graf.H;
  FeatureSet a, b;
  features->detectAndCompute(g1, cv::noArray(), a.keypoints, a.descriptors);
  features->detectAndCompute(g3, cv::noArray(), b.keypoints, b.descriptors);
  RatioMatchConfig rc;
  rc.ratio = 0.65;
  rc.same_laplacian_sign = same_sign;
  const std::vector<cv::DMatch> matches = ratio_match(a, b, rc);
  std::vector<cv::Point2f> src, dst;
  for (const cv::DMatch& m : matches) {
    src.push_back(a.keypoints[m.queryIdx].pt);
    dst.push_back(b.keypoints[m.trainIdx].pt);
  }
  std::vector<char> correct(matches.size(), 0);
  std::vector<char> gross(matches.size(), 0);
  if (!src.empty()) {
    std::vector<cv::Point2f> projected;
    cv::perspectiveTransform(src, projected, H);
    for (std::size_t i = 0; i < src.size(); ++i) {
      const double error = cv::norm(projected[i] - dst[i]);
      correct[i] = error <= kWrongReprojectionPx ? 1 : 0;
      gross[i] = error > kGrossReprojectionPx ? 1 : 0;
    }
  }
  const int n_correct = static_cast<int>(std::count(correct.begin(), correct.end(), 1));
  std::vector<GrafRow> rows;
  for (int method : homography_methods()) {
    GrafRow r;
    r.detector = name;
    r.method = method_name(method);
    r.template_keypoints = static_cast<int>(a.size());
    r.scene_keypoints = static_cast<int>(b.size());
    r.matches = static_cast<int>(matches.size());
    r.wrong_before = matches.empty() ? 0.0 : 1.0 - static_cast<double>(n_correct) / matches.size();
    if (src.size() >= 4) {
      cv::Mat inliers;
      const auto t0 = Clock::now();
      cv::findHomography(src, dst, method, kWrongReprojectionPx, inliers, 2000, 0.995);
      r.ransac_ms = ms_since(t0);
      int gross_inliers = 0;
      for (int i = 0; i < inliers.rows; ++i) {
        if (!inliers.at<uchar>(i)) continue;
        ++r.inliers;
        r.correct_inliers += correct[i];
        gross_inliers += gross[i];
      }
      r.wrong_after =
          r.inliers > 0 ? 1.0 - static_cast<double>(r.correct_inliers) / r.inliers : 0.0;
      r.gross_after = r.inliers > 0 ? static_cast<double>(gross_inliers) / r.inliers : 0.0;
    }
    rows.push_back(r);
  }
  return rows;
}

namespace {

// Reference corners from an independent estimate: OpenCV SIFT, 0.75 ratio, RANSAC.
std::array<cv::Point2f, 4> sift_reference_corners(const cv::Mat& object, const cv::Mat& scene) {
  auto sift = cv::SIFT::create();
  FeatureSet a, b;
  sift->detectAndCompute(object, cv::noArray(), a.keypoints, a.descriptors);
  sift->detectAndCompute(scene, cv::noArray(), b.keypoints, b.descriptors);
  RatioMatchConfig rc;
  rc.ratio = 0.75;
  rc.same_laplacian_sign = false;
  std::vector<cv::Point2f> src, dst;
  for (const cv::DMatch& m : ratio_match(a, b, rc)) {
    src.push_back(a.keypoints[m.queryIdx].pt);
    dst.push_back(b.keypoints[m.trainIdx].pt);
  }
  if (src.size() < 4) throw std::runtime_error("SIFT reference found too few matches");
  const cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, 3.0);
  const float w = static_cast<float>(object.cols), h = static_cast<float>(object.rows);
  std::vector<cv::Point2f> c{{0, 0}, {w, 0}, {w, h}, {0, h}}, p;
  cv::perspectiveTransform(c, p, H);
  return {p[0], p[1], p[2], p[3]};
}

}  // namespace

std::vector<BoxRow> bench_box(const std::string& data_dir) {
  const cv::Mat box = load_gray(data_dir, "box.png");
  const cv::Mat scene = load_gray(data_dir, "box_in_scene.png");
  const auto reference = sift_reference_corners(box, scene);
  std::vector<BoxRow> rows;
  for (int method : homography_methods()) {
    RecognizerConfig config;
    config.homography_method = method;
    const Recognition r = TargetRecognizer(box, config).recognize(scene);
    BoxRow row;
    row.method = method_name(method);
    row.recognized = r.recognized;
    row.matches = r.matches_before_ransac;
    row.inliers = r.inliers;
    row.reject_reason = r.reject_reason;
    for (int i = 0; i < 4; ++i) {
      row.corner_error_px = std::max(row.corner_error_px, cv::norm(r.corners[i] - reference[i]));
    }
    rows.push_back(row);
  }
  return rows;
}

}  // namespace relay::bench::perception_bench

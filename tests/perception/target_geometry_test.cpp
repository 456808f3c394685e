#include "relay/perception/target_geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "relay/perception/scene_synthesizer.hpp"
#include "relay/perception/target_recognizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

constexpr double kDeg = CV_PI / 180.0;
const std::chrono::system_clock::time_point kTime{std::chrono::seconds(1'800'000'000)};
const cv::Size kTemplate{324, 223};  // box.png

// A recognition whose homography scales the template by `sx`, `sy` and puts its centre at (u, v).
Recognition fake_recognition(double u, double v, double sx, double sy = -1.0) {
  if (sy < 0) sy = sx;
  Recognition r;
  r.recognized = true;
  r.homography = cv::Matx33d(sx, 0, u - sx * kTemplate.width / 2.0, 0, sy,
                             v - sy * kTemplate.height / 2.0, 0, 0, 1);
  const float w = static_cast<float>(kTemplate.width), h = static_cast<float>(kTemplate.height);
  const std::array<cv::Point2f, 4> t{cv::Point2f{0, 0}, {w, 0}, {w, h}, {0, h}};
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d p = r.homography * cv::Vec3d(t[i].x, t[i].y, 1);
    r.corners[i] = cv::Point2f(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
  }
  r.matches_before_ransac = 80;
  r.inliers = 60;
  return r;
}

TargetGeometryConfig with_width(double width_mm) {
  TargetGeometryConfig c;
  c.template_width_mm = width_mm;
  return c;
}

TEST(CameraModel, FocalLengthPutsTheFieldOfViewEdgesAtTheImageEdges) {
  for (const double hfov : {57.0, 90.0, 30.0}) {
    TargetGeometryConfig c;
    c.camera.horizontal_fov_deg = hfov;
    const TargetGeometry g(kTemplate, c);
    EXPECT_NEAR(g.bearing_rad(0.0), hfov / 2 * kDeg, 1e-12) << hfov;
    EXPECT_NEAR(g.bearing_rad(640.0), -hfov / 2 * kDeg, 1e-12) << hfov;
    EXPECT_NEAR(g.bearing_rad(320.0), 0.0, 1e-12);
  }
  // Kinect v1 RGB: 57 degrees over 640 px.
  EXPECT_NEAR(CameraModel{}.focal_length_px(), 320.0 / std::tan(28.5 * kDeg), 1e-9);
}

TEST(TargetGeometry, BearingIsPositiveLeftOfTheOpticalAxis) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const double f = g.config().camera.focal_length_px();
  for (const double bearing_deg : {-25.0, -10.0, -0.5, 0.0, 3.0, 10.0, 25.0}) {
    const double u = 320.0 - f * std::tan(bearing_deg * kDeg);
    const TargetObservation obs = g.observe(fake_recognition(u, 200.0, 0.5), 3, kTime);
    ASSERT_TRUE(obs.recognized);
    EXPECT_NEAR(obs.bearing_deg(), bearing_deg, 1e-4);
    EXPECT_NEAR(obs.center.x_px, u, 1e-3);
    EXPECT_NEAR(obs.center.y_px, 200.0, 1e-3);
  }
  // A principal point off the image centre moves the axis.
  TargetGeometryConfig shifted = with_width(200.0);
  shifted.camera.principal_x_px = 300.0;
  EXPECT_NEAR(TargetGeometry(kTemplate, shifted).bearing_rad(300.0), 0.0, 1e-12);
}

TEST(TargetGeometry, RangeFromTemplateSize) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const double f = g.config().camera.focal_length_px();
  for (const double scale : {0.25, 0.5, 1.0, 1.7}) {
    const TargetObservation obs = g.observe(fake_recognition(320, 240, scale), 1, kTime);
    ASSERT_TRUE(obs.range_mm.has_value());
    EXPECT_EQ(obs.range_source, RangeSource::kTemplateSize);
    EXPECT_NEAR(obs.apparent_width_px, scale * kTemplate.width, 1e-6);
    EXPECT_NEAR(*obs.range_mm, f * 200.0 / (scale * kTemplate.width), 1e-6);
    EXPECT_FALSE(obs.depth_range_mm.has_value());
  }
}

TEST(TargetGeometry, ForeshorteningOfOneAxisDoesNotChangeTheRange) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const auto square = g.observe(fake_recognition(320, 240, 0.6), 1, kTime);
  const auto yawed = g.observe(fake_recognition(320, 240, 0.6 * 0.7, 0.6), 1, kTime);
  const auto pitched = g.observe(fake_recognition(320, 240, 0.6, 0.6 * 0.8), 1, kTime);
  ASSERT_TRUE(square.range_mm && yawed.range_mm && pitched.range_mm);
  EXPECT_NEAR(*yawed.range_mm, *square.range_mm, 1e-6);
  EXPECT_NEAR(*pitched.range_mm, *square.range_mm, 1e-6);
}

TEST(TargetGeometry, CopiesConfidenceAndTime) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const TargetObservation obs = g.observe(fake_recognition(320, 240, 0.5), 42, kTime);
  EXPECT_EQ(obs.frame_seq, 42u);
  EXPECT_EQ(obs.time, kTime);
  EXPECT_EQ(obs.inliers, 60);
  EXPECT_DOUBLE_EQ(obs.confidence, 60.0 / 80.0);
}

TEST(TargetGeometry, NotRecognizedHasNoGeometry) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  Recognition r = fake_recognition(100, 100, 0.5);
  r.recognized = false;
  const TargetObservation obs = g.observe(r, 5, kTime, cv::Mat(480, 640, CV_16U, cv::Scalar(1500)));
  EXPECT_FALSE(obs.recognized);
  EXPECT_FALSE(obs.range_mm.has_value());
  EXPECT_EQ(obs.range_source, RangeSource::kNone);
  EXPECT_EQ(obs.frame_seq, 5u);
}

TEST(TargetGeometry, WithoutWidthOrDepthThereIsNoRange) {
  const TargetGeometry g(kTemplate);
  const TargetObservation obs = g.observe(fake_recognition(320, 240, 0.5), 1, kTime);
  EXPECT_TRUE(obs.recognized);
  EXPECT_FALSE(obs.range_mm.has_value());
  EXPECT_EQ(obs.range_source, RangeSource::kNone);
  EXPECT_EQ(to_string(obs.range_source), "none");
}

// Kinect-like depth: background at 3000 mm, the target quadrilateral at `target_mm`, with holes
// (0 = no reading) and out-of-range speckle inside the target.
cv::Mat synthetic_depth(const Recognition& r, std::uint16_t target_mm, int hole_every,
                        int speckle_every) {
  cv::Mat depth(480, 640, CV_16U, cv::Scalar(3000));
  cv::Mat mask = cv::Mat::zeros(depth.size(), CV_8U);
  std::vector<cv::Point> quad;
  for (const auto& c : r.corners) quad.emplace_back(cvRound(c.x), cvRound(c.y));
  cv::fillConvexPoly(mask, quad, cv::Scalar(255));
  int n = 0;
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      if (mask.at<std::uint8_t>(y, x) == 0) continue;
      ++n;
      std::uint16_t v = target_mm;
      if (hole_every > 0 && n % hole_every == 0) v = 0;
      if (speckle_every > 0 && n % speckle_every == 1) v = (n % 2) ? 6000 : 300;
      depth.at<std::uint16_t>(y, x) = v;
    }
  }
  return depth;
}

TEST(TargetGeometry, RangeFromDepthIsTheMedianOfValidPixelsInside) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const Recognition r = fake_recognition(300, 220, 0.6);
  const cv::Mat depth = synthetic_depth(r, 1500, 3, 7);
  const TargetObservation obs = g.observe(r, 1, kTime, depth);
  ASSERT_TRUE(obs.range_mm.has_value());
  EXPECT_EQ(obs.range_source, RangeSource::kDepth);
  EXPECT_EQ(*obs.range_mm, 1500.0);
  EXPECT_GT(obs.depth_samples, 0);
  // The size estimate is still reported for comparison.
  ASSERT_TRUE(obs.size_range_mm.has_value());
  EXPECT_NEAR(*obs.size_range_mm, g.config().camera.focal_length_px() * 200.0 / (0.6 * 324), 1e-6);
}

TEST(TargetGeometry, DepthMedianFollowsTheMajority) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const Recognition r = fake_recognition(320, 240, 0.5);
  cv::Mat depth = synthetic_depth(r, 1200, 0, 0);
  // Left 40 % of the target's box at 2500 mm: the median stays on the majority.
  const cv::Rect box =
      cv::boundingRect(std::vector<cv::Point2f>(r.corners.begin(), r.corners.end()));
  const cv::Rect left(box.x, box.y, box.width * 2 / 5, box.height);
  depth(left).setTo(cv::Scalar(2500));
  const TargetObservation obs = g.observe(r, 1, kTime, depth);
  ASSERT_TRUE(obs.depth_range_mm.has_value());
  EXPECT_EQ(*obs.depth_range_mm, 1200.0);
}

TEST(TargetGeometry, DepthImageAtHalfResolution) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const Recognition r = fake_recognition(280, 260, 0.7);
  cv::Mat half;
  cv::resize(synthetic_depth(r, 2100, 5, 0), half, cv::Size(320, 240), 0, 0, cv::INTER_NEAREST);
  const TargetObservation obs = g.observe(r, 1, kTime, half);
  ASSERT_TRUE(obs.depth_range_mm.has_value());
  EXPECT_EQ(*obs.depth_range_mm, 2100.0);
}

TEST(TargetGeometry, SparseOrMissingDepthFallsBackToTheTemplateSize) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const Recognition r = fake_recognition(320, 240, 0.5);
  // A reading in one column of ten: below min_valid_depth_share.
  cv::Mat striped(480, 640, CV_16U, cv::Scalar(0));
  for (int x = 0; x < striped.cols; x += 10) striped.col(x).setTo(cv::Scalar(1500));
  const TargetObservation sparse = g.observe(r, 1, kTime, striped);
  EXPECT_GT(sparse.depth_samples, 0);
  EXPECT_EQ(sparse.range_source, RangeSource::kTemplateSize);
  EXPECT_FALSE(sparse.depth_range_mm.has_value());
  // Everything beyond the Kinect's 4 m.
  const TargetObservation far = g.observe(r, 1, kTime, cv::Mat(480, 640, CV_16U, cv::Scalar(4500)));
  EXPECT_EQ(far.range_source, RangeSource::kTemplateSize);
  EXPECT_EQ(far.depth_samples, 0);
  // A quadrilateral entirely outside the depth image.
  const TargetObservation outside = g.observe(fake_recognition(2000, 2000, 0.2), 1, kTime,
                                              cv::Mat(480, 640, CV_16U, cv::Scalar(1500)));
  EXPECT_EQ(outside.range_source, RangeSource::kTemplateSize);
}

TEST(TargetGeometry, RejectsBadInput) {
  const TargetGeometry g(kTemplate, with_width(200.0));
  const Recognition r = fake_recognition(320, 240, 0.5);
  EXPECT_THROW(g.observe(r, 1, kTime, cv::Mat(480, 640, CV_32F, cv::Scalar(1.5))),
               std::invalid_argument);
  EXPECT_THROW(g.observe(r, 1, kTime, cv::Mat(480, 640, CV_16UC3)), std::invalid_argument);

  const auto make = [](auto edit, cv::Size size = kTemplate) {
    TargetGeometryConfig c;
    edit(c);
    return TargetGeometry(size, c);
  };
  EXPECT_THROW(make([](auto& c) { c.camera.horizontal_fov_deg = 0.0; }), std::invalid_argument);
  EXPECT_THROW(make([](auto& c) { c.camera.horizontal_fov_deg = 180.0; }), std::invalid_argument);
  EXPECT_THROW(make([](auto& c) { c.camera.horizontal_fov_deg = std::nan(""); }),
               std::invalid_argument);
  EXPECT_THROW(make([](auto& c) { c.camera.image_width_px = 0; }), std::invalid_argument);
  EXPECT_THROW(make([](auto& c) { c.template_width_mm = -1.0; }), std::invalid_argument);
  EXPECT_THROW(make([](auto& c) { c.min_depth_mm = 4000.0; }), std::invalid_argument);
  EXPECT_THROW(make([](auto&) {}, cv::Size(0, 10)), std::invalid_argument);
}

// End to end on synthesized frames: ground truth from the synthesizer's homography and the Kinect
// focal length.
TEST(TargetGeometry, MatchesGroundTruthOnSynthesizedScenes) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const TargetRecognizer recognizer(box);
  const TargetGeometry g(box.size(), with_width(600.0));
  const double f = g.config().camera.focal_length_px();
  for (const double scale : {0.45, 0.7, 1.0}) {
    SceneConfig scene;
    scene.seed = 5;
    scene.target_scale = scale;
    scene.target_motion_px = 90.0;  // frame 0: 90 px right of the centre
    scene.target_rotation_deg = 0.0;
    scene.target_scale_swing = 0.0;
    scene.target_perspective = 0.0;
    const SceneSynthesizer synth(box, scene);
    const SyntheticFrame frame = synth.render(0);
    const Recognition r = recognizer.recognize(frame.image);
    ASSERT_TRUE(r.recognized) << "scale " << scale << ": " << r.reject_reason;
    const TargetObservation obs = g.observe(r, 0, kTime);

    const double truth_range_mm = f * 600.0 / (scale * box.cols);
    const cv::Vec3d c = frame.homography * cv::Vec3d(box.cols / 2.0, box.rows / 2.0, 1.0);
    const double truth_bearing = std::atan2(320.0 - c[0] / c[2], f);
    ASSERT_TRUE(obs.range_mm.has_value());
    EXPECT_NEAR(*obs.range_mm, truth_range_mm, 0.03 * truth_range_mm) << "scale " << scale;
    EXPECT_NEAR(obs.bearing_rad, truth_bearing, 0.2 * kDeg) << "scale " << scale;
    EXPECT_LT(obs.bearing_rad, 0.0) << "target right of centre";

    // With the Kinect depth image of the same scene.
    cv::Mat depth(frame.image.size(), CV_16U, cv::Scalar(3500));
    depth.setTo(cv::Scalar(static_cast<int>(std::lround(truth_range_mm))), frame.target_mask);
    const TargetObservation with_depth = g.observe(r, 0, kTime, depth);
    EXPECT_EQ(with_depth.range_source, RangeSource::kDepth);
    EXPECT_NEAR(*with_depth.range_mm, truth_range_mm, 1.0);
  }
}

}  // namespace
}  // namespace relay::perception

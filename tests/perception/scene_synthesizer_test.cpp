#include "relay/perception/scene_synthesizer.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "sample_data.hpp"

namespace relay::perception {
namespace {

cv::Mat test_template() {
  cv::Mat t(120, 160, CV_8U);
  cv::randu(t, 0, 255);
  return t;
}

TEST(SceneSynthesizer, IsDeterministicPerSeedAndFrame) {
  const cv::Mat tmpl = test_template();
  SceneConfig config;
  config.seed = 5;
  const SceneSynthesizer a(tmpl, config), b(tmpl, config);
  const SyntheticFrame fa = a.render(12), fb = b.render(12);
  EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
  // Random access: rendering other frames in between changes nothing.
  a.render(3);
  EXPECT_EQ(cv::norm(a.render(12).image, fa.image, cv::NORM_INF), 0.0);
  config.seed = 6;
  const SceneSynthesizer c(tmpl, config);
  EXPECT_GT(cv::norm(c.render(12).image, fa.image, cv::NORM_L1), 0.0);
}

TEST(SceneSynthesizer, GroundTruthIsConsistent) {
  const cv::Mat tmpl = test_template();
  const SceneSynthesizer synth(tmpl, SceneConfig{});
  const SyntheticFrame f = synth.render(20);
  EXPECT_EQ(f.image.size(), cv::Size(640, 480));
  EXPECT_EQ(f.image.type(), CV_8UC3);
  std::vector<cv::Point2f> src{{0, 0}, {160, 0}, {160, 120}, {0, 120}}, dst;
  cv::perspectiveTransform(src, dst, f.homography);
  for (int i = 0; i < 4; ++i) EXPECT_LT(cv::norm(dst[i] - f.corners[i]), 1e-3);
  const std::vector<cv::Point2f> quad(f.corners.begin(), f.corners.end());
  EXPECT_NEAR(cv::countNonZero(f.target_mask), cv::contourArea(quad), 0.05 * cv::contourArea(quad));
  // The target moves, so it is foreground; the shapes add to it.
  EXPECT_GT(cv::countNonZero(f.foreground_mask), cv::countNonZero(f.target_mask));
  EXPECT_EQ(f.distractor_boxes.size(), 3u);
  // The homography changes over frames.
  EXPECT_GT(cv::norm(cv::Mat(synth.homography(0)), cv::Mat(synth.homography(40))), 1.0);
}

TEST(SceneSynthesizer, ShapesMoveAndOccludersArePainted) {
  const cv::Mat tmpl(120, 160, CV_8U, cv::Scalar(128));
  SceneConfig config;
  config.occluders = {cv::Rect2f(0, 0, 80, 120)};
  config.noise_sigma = 0.0;
  const SceneSynthesizer synth(tmpl, config);
  // The painted half differs from the flat template, the other half does not.
  cv::Mat gray;
  cv::cvtColor(synth.template_image(), gray, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(gray(cv::Rect(0, 0, 80, 120)), mean, stddev);
  EXPECT_GT(stddev[0], 20.0);
  cv::meanStdDev(gray(cv::Rect(80, 0, 80, 120)), mean, stddev);
  EXPECT_EQ(stddev[0], 0.0);
  EXPECT_NE(synth.render(0).distractor_boxes[0], synth.render(10).distractor_boxes[0]);
}

TEST(SceneSynthesizer, RejectsBadInput) {
  EXPECT_THROW(SceneSynthesizer(cv::Mat(), SceneConfig{}), std::invalid_argument);
  SceneConfig tiny;
  tiny.frame_size = cv::Size(32, 32);
  EXPECT_THROW(SceneSynthesizer(test_template(), tiny), std::invalid_argument);
}

TEST(SyntheticFrameSource, DeliversFramesAndEnds) {
  const SceneSynthesizer synth(test_template(), SceneConfig{});
  SyntheticFrameSource source(synth, 2);
  cv::Mat frame;
  ASSERT_TRUE(source.read(frame));
  EXPECT_EQ(source.frame_seq(), 0u);
  ASSERT_TRUE(source.read(frame));
  EXPECT_EQ(source.frame_seq(), 1u);
  EXPECT_EQ(cv::norm(frame, synth.render(1).image, cv::NORM_INF), 0.0);
  EXPECT_EQ(source.last().corners, synth.render(1).corners);
  EXPECT_FALSE(source.read(frame));
}

}  // namespace
}  // namespace relay::perception

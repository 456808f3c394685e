#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "relay/perception/attention_tracker.hpp"
#include "relay/perception/dynamic_obstacle_detector.hpp"

namespace relay::perception {
namespace {

cv::Mat textured_frame() {
  cv::Mat frame(240, 320, CV_8UC3);
  cv::RNG rng(4);
  rng.fill(frame, cv::RNG::UNIFORM, cv::Scalar::all(60), cv::Scalar::all(70));
  return frame;
}

TEST(BackgroundImage, RemovesTheWindow) {
  const cv::Mat frame = textured_frame();
  cv::Mat valid;
  const cv::Rect window(50, 40, 60, 30);
  const cv::Mat bg = background_image(frame, window, &valid);
  EXPECT_EQ(cv::countNonZero(valid == 0), window.area());
  cv::Mat gray;
  cv::cvtColor(bg, gray, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(gray(window)), 0);
  EXPECT_EQ(cv::norm(bg(cv::Rect(0, 0, 50, 240)), frame(cv::Rect(0, 0, 50, 240)), cv::NORM_INF),
            0.0);
  // No window: the background image is the frame.
  EXPECT_EQ(cv::norm(background_image(frame, std::nullopt), frame, cv::NORM_INF), 0.0);
}

TEST(DynamicObstacleDetector, FindsWhatAppearsBetweenBackgroundImages) {
  DynamicObstacleDetector detector;
  const cv::Mat first = textured_frame();
  const ObstacleResult r0 = detector.update(first, std::nullopt);
  EXPECT_FALSE(r0.has_previous);
  EXPECT_TRUE(r0.obstacles.empty());

  cv::Mat second = first.clone();
  const cv::Rect obstacle(200, 100, 40, 50);
  second(obstacle).setTo(cv::Scalar(200, 200, 200));
  const ObstacleResult r1 = detector.update(second, std::nullopt);
  EXPECT_TRUE(r1.has_previous);
  ASSERT_EQ(r1.obstacles.size(), 1u);
  const cv::Rect found = r1.obstacles[0].box;
  EXPECT_GT((found & obstacle).area(), 0.8 * obstacle.area());
  EXPECT_LT(found.area(), 1.3 * obstacle.area());
}

TEST(DynamicObstacleDetector, IgnoresChangesInsideTheWindow) {
  DynamicObstacleDetector detector;
  const cv::Mat first = textured_frame();
  const cv::Rect window(40, 40, 80, 80);
  detector.update(first, window);
  cv::Mat second = first.clone();
  second(cv::Rect(50, 50, 40, 40)).setTo(cv::Scalar(250, 250, 250));  // the target moved
  const ObstacleResult r = detector.update(second, window);
  EXPECT_TRUE(r.obstacles.empty());
  EXPECT_EQ(cv::countNonZero(r.difference_mask), 0);
}

TEST(DynamicObstacleDetector, RejectsBadInput) {
  ObstacleConfig bad;
  bad.difference_threshold = 300;
  EXPECT_THROW(DynamicObstacleDetector{bad}, std::invalid_argument);
  DynamicObstacleDetector detector;
  EXPECT_THROW(detector.update(cv::Mat(), std::nullopt), std::invalid_argument);
  EXPECT_THROW(detector.update(cv::Mat::zeros(10, 10, CV_32F), std::nullopt),
               std::invalid_argument);
  // A new frame size restarts instead of comparing unrelated images.
  detector.update(cv::Mat::zeros(20, 20, CV_8UC3), std::nullopt);
  EXPECT_FALSE(detector.update(cv::Mat::zeros(30, 30, CV_8UC3), std::nullopt).has_previous);
}

}  // namespace
}  // namespace relay::perception

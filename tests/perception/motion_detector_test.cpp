#include "relay/perception/motion_detector.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/videoio.hpp>

#include "relay/perception/scene_synthesizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

SceneConfig static_target_scene() {
  SceneConfig c;
  c.seed = 1;
  c.frame_size = cv::Size(320, 240);
  c.target_scale = 0.4;
  c.target_motion_px = 0.0;
  c.target_rotation_deg = 0.0;
  c.target_scale_swing = 0.0;
  c.target_perspective = 0.0;
  return c;
}

MaskScore mean_score(MotionDetectorConfig config, int warmup, int frames) {
  const SceneSynthesizer synth(test::load_gray("box.png"), static_target_scene());
  MotionDetector detector(config);
  MaskScore mean;
  int n = 0;
  for (int i = 0; i < warmup + frames; ++i) {
    const SyntheticFrame f = synth.render(i);
    const MotionResult r = detector.apply(f.image);
    if (i < warmup) continue;
    const MaskScore s = score_mask(r.foreground_mask, f.foreground_mask);
    mean.precision += s.precision;
    mean.recall += s.recall;
    ++n;
  }
  mean.precision /= n;
  mean.recall /= n;
  return mean;
}

TEST(MotionDetector, MogFindsSynthesizedMovingShapes) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const MaskScore s = mean_score({}, 25, 10);
  RecordProperty("precision", std::to_string(s.precision));
  RecordProperty("recall", std::to_string(s.recall));
  EXPECT_GT(s.precision, 0.75);
  EXPECT_GT(s.recall, 0.5);
}

TEST(MotionDetector, Mog2IsSelectable) {
  RELAY_REQUIRE_SAMPLE("box.png");
  MotionDetectorConfig config;
  config.model = MotionDetectorConfig::Model::kMog2;
  const MaskScore s = mean_score(config, 25, 10);
  EXPECT_GT(s.precision, 0.4);
  EXPECT_GT(s.recall, 0.5);
}

TEST(MotionDetector, FindsPeopleWalkingInVtest) {
  RELAY_REQUIRE_SAMPLE("vtest.avi");
  cv::VideoCapture video(test::sample_path("vtest.avi"));
  ASSERT_TRUE(video.isOpened());
  MotionDetectorConfig config;
  config.min_area_px = 200;
  MotionDetector detector(config);
  constexpr int kWarmup = 25;
  constexpr int kScored = 15;
  int frames_with_blobs = 0;
  cv::Mat frame;
  for (int i = 0; i < kWarmup + kScored && video.read(frame); ++i) {
    const MotionResult r = detector.apply(frame);
    if (i < kWarmup) continue;
    ASSERT_EQ(r.foreground_mask.size(), frame.size());
    // People are a small part of the view: a sane model never flags most of the frame.
    EXPECT_LT(cv::countNonZero(r.foreground_mask), static_cast<int>(frame.total() / 3));
    if (!r.blobs.empty()) ++frames_with_blobs;
    for (const MotionBlob& b : r.blobs) {
      EXPECT_GE(b.area_px, config.min_area_px);
      EXPECT_LE(b.area_px, b.box.area());
      EXPECT_TRUE(b.box.contains(cv::Point(cvRound(b.centroid.x), cvRound(b.centroid.y))) ||
                  b.area_px < b.box.area());
      EXPECT_TRUE((b.box & cv::Rect(0, 0, frame.cols, frame.rows)) == b.box);
    }
  }
  EXPECT_EQ(detector.frames_seen(), static_cast<std::uint64_t>(kWarmup + kScored));
  EXPECT_GE(frames_with_blobs, kScored - 2);
}

TEST(MotionDetector, RejectsBadConfigurationAndFrames) {
  MotionDetectorConfig bad;
  bad.mixtures = 0;
  EXPECT_THROW(MotionDetector{bad}, std::invalid_argument);
  bad = {};
  bad.history = 0;
  EXPECT_THROW(MotionDetector{bad}, std::invalid_argument);
  bad = {};
  bad.background_ratio = 1.5;
  EXPECT_THROW(MotionDetector{bad}, std::invalid_argument);
  bad = {};
  bad.min_area_px = 10;
  bad.max_area_px = 5;
  EXPECT_THROW(MotionDetector{bad}, std::invalid_argument);

  MotionDetector detector;
  EXPECT_THROW(detector.apply(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(detector.apply(cv::Mat::zeros(48, 64, CV_32F)), std::invalid_argument);
  detector.apply(cv::Mat::zeros(48, 64, CV_8UC3));
  EXPECT_THROW(detector.apply(cv::Mat::zeros(40, 64, CV_8UC3)), std::invalid_argument);
  detector.reset();
  EXPECT_NO_THROW(detector.apply(cv::Mat::zeros(40, 64, CV_8UC3)));
}

TEST(FindBlobs, FiltersByArea) {
  cv::Mat mask = cv::Mat::zeros(100, 100, CV_8U);
  mask(cv::Rect(10, 10, 20, 10)).setTo(255);  // 200 px
  mask(cv::Rect(60, 60, 3, 3)).setTo(255);    // 9 px
  const auto blobs = find_blobs(mask, 50, 1000);
  ASSERT_EQ(blobs.size(), 1u);
  EXPECT_EQ(blobs[0].box, cv::Rect(10, 10, 20, 10));
  EXPECT_EQ(blobs[0].area_px, 200);
  EXPECT_NEAR(blobs[0].centroid.x, 19.5, 1e-9);
  EXPECT_EQ(find_blobs(mask, 0, 1000).size(), 2u);
  EXPECT_THROW(find_blobs(cv::Mat::zeros(5, 5, CV_32F), 0, 10), std::invalid_argument);
}

TEST(ScoreMask, CountsAgreement) {
  cv::Mat truth = cv::Mat::zeros(10, 10, CV_8U);
  truth(cv::Rect(0, 0, 5, 10)).setTo(255);  // 50 px
  const MaskScore same = score_mask(truth, truth);
  EXPECT_DOUBLE_EQ(same.precision, 1.0);
  EXPECT_DOUBLE_EQ(same.recall, 1.0);
  EXPECT_DOUBLE_EQ(same.f1, 1.0);
  cv::Mat predicted = cv::Mat::zeros(10, 10, CV_8U);
  predicted(cv::Rect(0, 0, 10, 5)).setTo(1);  // 50 px, 25 overlap
  const MaskScore half = score_mask(predicted, truth);
  EXPECT_EQ(half.true_positive, 25);
  EXPECT_EQ(half.false_positive, 25);
  EXPECT_EQ(half.false_negative, 25);
  EXPECT_DOUBLE_EQ(half.precision, 0.5);
  EXPECT_DOUBLE_EQ(half.recall, 0.5);
  const MaskScore none = score_mask(cv::Mat::zeros(10, 10, CV_8U), truth);
  EXPECT_DOUBLE_EQ(none.recall, 0.0);
  EXPECT_THROW(score_mask(truth, cv::Mat::zeros(5, 5, CV_8U)), std::invalid_argument);
  EXPECT_THROW(score_mask(cv::Mat::zeros(10, 10, CV_32F), truth), std::invalid_argument);
}

}  // namespace
}  // namespace relay::perception

namespace relay::perception {
namespace {

TEST(MotionDetector, HalfResolutionModelStillFindsTheShapes) {
  RELAY_REQUIRE_SAMPLE("box.png");
  MotionDetectorConfig config;
  config.model_downscale = 2;
  const MaskScore s = mean_score(config, 25, 10);
  RecordProperty("precision", std::to_string(s.precision));
  RecordProperty("recall", std::to_string(s.recall));
  EXPECT_GT(s.precision, 0.7);
  EXPECT_GT(s.recall, 0.5);
  MotionDetectorConfig bad;
  bad.model_downscale = 0;
  EXPECT_THROW(MotionDetector{bad}, std::invalid_argument);
}

TEST(MotionDetector, LeavesTheCallersFrameUntouched) {
  // The smoothing once ran in place on a frame that shared the caller's pixels.
  for (const bool gray : {false, true}) {
    for (const int downscale : {1, 2}) {
      MotionDetectorConfig config;
      config.grayscale = gray;
      config.model_downscale = downscale;
      MotionDetector detector(config);
      cv::Mat frame(120, 160, CV_8UC3);
      cv::randu(frame, 0, 255);
      const cv::Mat copy = frame.clone();
      const MotionResult r = detector.apply(frame);
      EXPECT_EQ(cv::norm(frame, copy, cv::NORM_INF), 0.0) << gray << " " << downscale;
      EXPECT_EQ(r.foreground_mask.size(), frame.size());
    }
  }
}

}  // namespace
}  // namespace relay::perception

namespace relay::perception {
namespace {

TEST(FindBlobs, ReportsFrameCoordinatesAndFiltersByArea) {
  cv::Mat mask = cv::Mat::zeros(240, 320, CV_8U);
  mask(cv::Rect(200, 150, 30, 20)).setTo(255);  // 600 px
  mask(cv::Rect(40, 100, 10, 10)).setTo(255);   // 100 px
  mask(cv::Rect(300, 10, 2, 2)).setTo(255);     // 4 px, below min area
  const std::vector<MotionBlob> blobs = find_blobs(mask, 50, 10000);
  ASSERT_EQ(blobs.size(), 2u);
  const auto big = std::find_if(blobs.begin(), blobs.end(),
                                [](const MotionBlob& b) { return b.area_px == 600; });
  ASSERT_NE(big, blobs.end());
  EXPECT_EQ(big->box, cv::Rect(200, 150, 30, 20));
  EXPECT_NEAR(big->centroid.x, 214.5, 1e-9);
  EXPECT_NEAR(big->centroid.y, 159.5, 1e-9);
  EXPECT_TRUE(find_blobs(cv::Mat::zeros(240, 320, CV_8U), 1, 10000).empty());
}

}  // namespace
}  // namespace relay::perception

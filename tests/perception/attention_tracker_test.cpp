#include "relay/perception/attention_tracker.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "relay/perception/scene_synthesizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

double max_corner_error(const std::array<cv::Point2f, 4>& a, const std::array<cv::Point2f, 4>& b) {
  double e = 0.0;
  for (int i = 0; i < 4; ++i) e = std::max(e, cv::norm(a[i] - b[i]));
  return e;
}

class AttentionTrackerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RELAY_REQUIRE_SAMPLE("box.png");
    box_ = test::load_gray("box.png");
    SceneConfig config;
    config.seed = 21;
    config.target_scale = 0.6;
    synth_ = std::make_unique<SceneSynthesizer>(box_, config);
    recognizer_ = std::make_unique<TargetRecognizer>(box_);
  }

  cv::Mat box_;
  std::unique_ptr<SceneSynthesizer> synth_;
  std::unique_ptr<TargetRecognizer> recognizer_;
};

TEST_F(AttentionTrackerTest, SearchesFullFrameFirstThenOnlyTheWindow) {
  AttentionTracker tracker(*recognizer_);
  EXPECT_FALSE(tracker.window().has_value());
  for (int i = 0; i < 6; ++i) {
    const SyntheticFrame f = synth_->render(i);
    const TrackResult r = tracker.update(f.image);
    ASSERT_TRUE(r.recognition.recognized) << "frame " << i << ": " << r.recognition.reject_reason;
    EXPECT_EQ(r.mode, i == 0 ? SearchMode::kFullFrame : SearchMode::kWindow) << "frame " << i;
    EXPECT_FALSE(r.fell_back_to_full_frame);
    EXPECT_LT(max_corner_error(r.recognition.corners, f.corners), 4.0) << "frame " << i;
    ASSERT_TRUE(r.window.has_value());
    EXPECT_EQ(*r.window, r.recognition.window);
    if (i > 0) {
      // Features came only from the window grown by its margin: a keypoint belongs to the
      // pixel its position rounds to, as a mask is read (Surf::detect_and_compute_in).
      EXPECT_LT(r.search_region.area(), f.image.size().area() / 2);
      for (const cv::KeyPoint& kp : r.recognition.scene_points) {
        EXPECT_TRUE(r.search_region.contains(cv::Point(cvRound(kp.pt.x), cvRound(kp.pt.y))))
            << kp.pt << " outside " << r.search_region;
      }
    }
  }
}

TEST_F(AttentionTrackerTest, SearchesTheFullFrameAgainWhenTheTargetIsLost) {
  AttentionTracker tracker(*recognizer_);
  ASSERT_TRUE(tracker.update(synth_->render(0).image).recognition.recognized);
  ASSERT_TRUE(tracker.window().has_value());
  // The target leaves the view: the window search fails, the full-frame search too.
  const TrackResult lost = tracker.update(synth_->background());
  EXPECT_FALSE(lost.recognition.recognized);
  EXPECT_TRUE(lost.fell_back_to_full_frame);
  EXPECT_EQ(lost.mode, SearchMode::kFullFrame);
  EXPECT_FALSE(tracker.window().has_value());
  // It comes back somewhere: found by the full-frame search.
  const TrackResult back = tracker.update(synth_->render(60).image);
  EXPECT_TRUE(back.recognition.recognized) << back.recognition.reject_reason;
  EXPECT_EQ(back.mode, SearchMode::kFullFrame);
  EXPECT_FALSE(back.fell_back_to_full_frame);
}

// A target crossing the view at 164 px a frame, more than its width plus the margin: the window moved by
// the last displacement keeps it; without the prediction every window search loses it.
TEST_F(AttentionTrackerTest, TheWindowFollowsATargetFasterThanItsMargin) {
  cv::Mat target;
  cv::resize(box_, target, cv::Size(), 0.45, 0.45, cv::INTER_AREA);
  const cv::Mat background = synth_->background();
  const auto frame_at = [&](int x) {
    cv::Mat frame = background.clone();
    cv::Mat gray_target;
    cv::cvtColor(target, gray_target, cv::COLOR_GRAY2BGR);
    if (frame.channels() == 1) gray_target = target;
    gray_target.copyTo(frame(cv::Rect(x, 180, target.cols, target.rows)));
    return frame;
  };
  for (const bool predict : {true, false}) {
    AttentionConfig config;
    config.predict_motion = predict;
    AttentionTracker tracker(*recognizer_, config);
    for (int i = 0; i < 4; ++i) {
      const TrackResult r = tracker.update(frame_at(164 * i));
      ASSERT_TRUE(r.recognition.recognized)
          << "predict " << predict << ", frame " << i << ": " << r.recognition.reject_reason;
      // Frame 1 has no displacement to go by yet; from frame 2 on, the prediction holds.
      const bool expect_window = predict && i >= 2;
      EXPECT_EQ(!r.fell_back_to_full_frame && r.mode == SearchMode::kWindow, expect_window)
          << "predict " << predict << ", frame " << i;
    }
  }
}

TEST_F(AttentionTrackerTest, RegionMaskLimitsTheInitialSearch) {
  AttentionTracker tracker(*recognizer_);
  const SyntheticFrame f = synth_->render(3);
  const TrackResult r = tracker.update(f.image, f.target_mask);
  EXPECT_EQ(r.mode, SearchMode::kRegion);
  EXPECT_TRUE(r.recognition.recognized) << r.recognition.reject_reason;
  for (const cv::KeyPoint& kp : r.recognition.scene_points) {
    EXPECT_NE(f.target_mask.at<uchar>(cvRound(kp.pt.y), cvRound(kp.pt.x)), 0);
  }
}

TEST_F(AttentionTrackerTest, SearchWindowGrowsByMarginAndStaysInFrame) {
  AttentionConfig config;
  config.margin_fraction = 0.5;
  config.margin_px = 10;
  AttentionTracker tracker(*recognizer_, config);
  EXPECT_EQ(tracker.search_window(cv::Rect(100, 100, 40, 20), cv::Size(640, 480)),
            cv::Rect(70, 80, 100, 60));
  EXPECT_EQ(tracker.search_window(cv::Rect(0, 0, 40, 20), cv::Size(640, 480)),
            cv::Rect(0, 0, 70, 40));
  const TrackResult empty = tracker.update(cv::Mat());
  EXPECT_FALSE(empty.recognition.recognized);
  EXPECT_FALSE(tracker.window().has_value());
}

}  // namespace
}  // namespace relay::perception

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "relay/perception/grasp_bin_selector.hpp"
#include "relay/perception/scene_synthesizer.hpp"
#include "relay/perception/target_recognizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

// Occludes the given template bins (thirds along the longer axis) and returns the choice.
std::optional<GraspChoice> choose_with_occluded(const std::vector<int>& occluded_bins,
                                                Recognition* recognition_out = nullptr) {
  const cv::Mat box = test::load_gray("box.png");
  const TargetRecognizer recognizer(box);
  const GraspBinSelector selector(box.size(), recognizer.template_features().keypoints);
  SceneConfig config;
  config.seed = 3;
  config.distractor_count = 0;
  for (int b : occluded_bins) config.occluders.push_back(selector.bin_rects()[b]);
  const SceneSynthesizer synth(box, config);
  const Recognition r = recognizer.recognize(synth.render(5).image);
  if (recognition_out != nullptr) *recognition_out = r;
  return selector.select(r);
}

TEST(GraspBinSelector, SplitsAlongLongerAxisIntoEqualBins) {
  const std::vector<cv::KeyPoint> kps{cv::KeyPoint(10, 5, 9), cv::KeyPoint(50, 5, 9),
                                      cv::KeyPoint(110, 5, 9), cv::KeyPoint(119, 5, 9)};
  const GraspBinSelector wide(cv::Size(120, 40), kps);
  ASSERT_EQ(wide.bin_rects().size(), 3u);
  EXPECT_FLOAT_EQ(wide.bin_rects()[1].x, 40.f);
  EXPECT_FLOAT_EQ(wide.bin_rects()[1].width, 40.f);
  EXPECT_EQ(wide.template_counts(), (std::vector<int>{1, 1, 2}));
  const GraspBinSelector tall(cv::Size(40, 120), {});
  EXPECT_FLOAT_EQ(tall.bin_rects()[2].y, 80.f);
  EXPECT_FLOAT_EQ(tall.bin_rects()[2].height, 40.f);
  EXPECT_EQ(tall.bin_of({10.f, 130.f}), -1);
  EXPECT_THROW(GraspBinSelector(cv::Size(10, 10), {}, 0), std::invalid_argument);
  EXPECT_THROW(GraspBinSelector(cv::Size(0, 10), {}), std::invalid_argument);
}

TEST(GraspBinSelector, NothingWithoutRecognition) {
  const GraspBinSelector selector(cv::Size(120, 40), {});
  EXPECT_FALSE(selector.select(Recognition{}).has_value());
}

TEST(GraspBinSelector, AvoidsOneOccludedBin) {
  RELAY_REQUIRE_SAMPLE("box.png");
  for (int occluded : {0, 2}) {
    Recognition r;
    const auto choice = choose_with_occluded({occluded}, &r);
    ASSERT_TRUE(choice.has_value()) << r.reject_reason;
    EXPECT_NE(choice->best, occluded);
    for (const GraspBin& bin : choice->bins) {
      if (bin.index != occluded) {
        EXPECT_GT(bin.ratio, choice->bins[occluded].ratio);
      }
    }
    // The grasp point is the projected center of the chosen bin, inside the target.
    const GraspBin& best = choice->bins[choice->best];
    EXPECT_EQ(choice->grasp_point, best.center);
    const std::vector<cv::Point2f> quad(r.corners.begin(), r.corners.end());
    EXPECT_GT(cv::pointPolygonTest(quad, choice->grasp_point, false), 0);
  }
}

TEST(GraspBinSelector, PicksTheOnlyFreeBinWhenTwoAreOccluded) {
  RELAY_REQUIRE_SAMPLE("box.png");
  Recognition r;
  const auto choice = choose_with_occluded({0, 1}, &r);
  ASSERT_TRUE(choice.has_value()) << r.reject_reason;
  EXPECT_EQ(choice->best, 2);
}

}  // namespace
}  // namespace relay::perception

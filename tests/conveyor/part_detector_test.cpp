#include "relay/conveyor/part_detector.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <stdexcept>
#include <string>

#include "belt_scene.hpp"

namespace relay::conveyor {
namespace {

using test::BeltScene;
using test::BeltSceneConfig;
using test::SceneFrame;
using test::ScenePart;
using test::TruthPart;

const cv::Scalar kBelt{70, 74, 72};

// Distinct from the belt, and two close to it: 18 levels brighter in every channel (31 BGR levels
// away) and a shift of hue (24 levels away).
const cv::Scalar kRed{40, 50, 200};
const cv::Scalar kBlue{190, 90, 40};
const cv::Scalar kYellow{40, 200, 210};
const cv::Scalar kNearBelt = kBelt + cv::Scalar(18, 18, 18);
const cv::Scalar kNearBeltHue = kBelt + cv::Scalar(-16, 14, -10);

ScenePart part_at(double u, double v, double angle_deg, cv::Scalar bgr, double from_s) {
  ScenePart p;
  p.u_px_at_zero = u;
  p.v_px = v;
  p.angle_deg = angle_deg;
  p.bgr = bgr;
  p.visible_from_s = from_s;
  return p;
}

const Part* nearest(const PartDetection& d, double u, double v, double* distance = nullptr) {
  const Part* best = nullptr;
  double best_distance = INFINITY;
  for (const Part& p : d.parts) {
    const double dist = std::hypot(p.u_px - u, p.v_px - v);
    if (dist < best_distance) {
      best_distance = dist;
      best = &p;
    }
  }
  if (distance) *distance = best_distance;
  return best;
}

double angle_error_deg(double measured, double truth) {
  return std::abs(std::remainder(measured - truth, 90.0));
}

struct ResolutionCase {
  cv::Size size;
  bool belt_texture_moves;
};

void PrintTo(const ResolutionCase& c, std::ostream* os) {
  *os << c.size.width << "x" << c.size.height << (c.belt_texture_moves ? " moving" : " still")
      << " belt";
}

class PartDetectorAtResolution : public ::testing::TestWithParam<ResolutionCase> {};

// The paper's three frame sizes. Centroid within 0.5 mm on the belt (1.36 px/mm at 640 px wide)
// or 0.6 px, whichever is more: a binary mask places a straight edge to the pixel, so a centroid
// can be off by up to half a pixel, which at 320 x 240 is more than 0.5 mm. Orientation within
// 2 degrees, 4 at 320 x 240 where a part is 13.6 px across.
TEST_P(PartDetectorAtResolution, FindsEachPartAtItsCentreWithItsOrientation) {
  const ResolutionCase c = GetParam();
  const double scale = c.size.width / 640.0;
  BeltSceneConfig sc;
  sc.frame_size = c.size;
  sc.belt_texture_moves = c.belt_texture_moves;
  sc.belt_speed_px_s = 90.0 * scale;
  sc.duration_s = 4.0;
  // Put on the belt at 1 s, after the background model has seen the empty belt.
  const double v_mid = c.size.height / 2.0;
  sc.parts = {part_at(100 * scale, v_mid - 90 * scale, 0.0, kRed, 1.0),
              part_at(200 * scale, v_mid, 20.0, kBlue, 1.0),
              part_at(300 * scale, v_mid + 90 * scale, -35.0, kYellow, 1.0),
              part_at(150 * scale, v_mid + 60 * scale, 10.0, kNearBelt, 1.0)};
  const BeltScene scene(sc);
  PartDetector detector;
  const double tolerance_px = std::max(0.5 * 1.36 * scale, 0.6);
  const double angle_tolerance_deg = scale < 1.0 ? 4.0 : 2.0;
  int checked = 0;
  for (int f = 0; f < 60; ++f) {
    const SceneFrame frame = scene.render(f);
    const InputResult<PartDetection> d = detector.detect(frame.image);
    ASSERT_TRUE(d.has_value()) << d.error().message;
    ASSERT_EQ(d->foreground_mask.size(), c.size);
    if (frame.parts.empty()) {
      // The empty belt, moving texture and brightness change included, is all background.
      if (f > 0) {
        EXPECT_TRUE(d->parts.empty()) << "frame " << f;
      }
      continue;
    }
    // The model needs a few frames to call the whole of the part close to the belt's colour
    // foreground: its variances are still shrinking from their wide start.
    if (f < 40) continue;
    EXPECT_EQ(d->parts.size(), frame.parts.size()) << "frame " << f;
    for (const TruthPart& t : frame.parts) {
      double distance = 0.0;
      const Part* p = nearest(*d, t.u_px, t.v_px, &distance);
      ASSERT_NE(p, nullptr);
      EXPECT_LT(distance, tolerance_px) << "frame " << f << " part " << t.index;
      EXPECT_LT(angle_error_deg(p->orientation_deg, t.angle_deg), angle_tolerance_deg)
          << "frame " << f << " part " << t.index << " measured " << p->orientation_deg;
      EXPECT_EQ(p->shape, PartShape::kPart);
      EXPECT_FALSE(p->partial);
      EXPECT_GT(p->squareness, scale < 1.0 ? 0.4 : 0.6);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 20 * 4);
  EXPECT_NEAR(detector.part_side_px(), 27.2 * scale, 1e-9);
  EXPECT_DOUBLE_EQ(detector.frame_scale(), scale);
  EXPECT_EQ(detector.frames_seen(), 60u);
}

INSTANTIATE_TEST_SUITE_P(PaperSizes, PartDetectorAtResolution,
                         ::testing::Values(ResolutionCase{{320, 240}, true},
                                           ResolutionCase{{640, 480}, true},
                                           ResolutionCase{{640, 480}, false},
                                           ResolutionCase{{1280, 720}, true}),
                         [](const ::testing::TestParamInfo<ResolutionCase>& info) {
                           return std::to_string(info.param.size.width) + "x" +
                                  std::to_string(info.param.size.height) +
                                  (info.param.belt_texture_moves ? "MovingBelt" : "StillBelt");
                         });

TEST(PartDetector, FindsAPartWhoseHueIsCloseToTheBelt) {
  // 24 BGR levels from the belt, on a moving textured belt at the paper's 17 mm/s (23 px/s).
  // Put down at 2 s: until then the model's variances are still shrinking from their wide start.
  BeltSceneConfig sc;
  sc.belt_speed_px_s = 23.0;
  sc.duration_s = 5.0;
  sc.parts = {part_at(200.0, 300.0, 10.0, kNearBeltHue, 2.0)};
  const BeltScene scene(sc);
  PartDetector detector;
  int found = 0;
  for (int f = 0; f < 100; ++f) {
    const SceneFrame frame = scene.render(f);
    const InputResult<PartDetection> d = detector.detect(frame.image);
    ASSERT_TRUE(d.has_value());
    if (f < 65 || frame.parts.empty()) continue;
    const TruthPart& t = frame.parts.front();
    double distance = 0.0;
    const Part* p = nearest(*d, t.u_px, t.v_px, &distance);
    ASSERT_NE(p, nullptr) << "frame " << f;
    // 1 mm: the edges of a low-contrast part are less certain than a bright one's.
    EXPECT_LT(distance, 1.36) << "frame " << f;
    EXPECT_EQ(p->shape, PartShape::kPart) << "frame " << f;
    ++found;
  }
  EXPECT_EQ(found, 100 - 65);
}

TEST(PartDetector, TwoPartsCloseTogetherStayTwoAndTouchingPartsAreFlaggedMerged) {
  BeltSceneConfig sc;
  sc.duration_s = 3.0;
  const double side = test::part_side_px_for_width(640);
  // 6 px (4.4 mm) between edges along the belt, and across it; then a pair that touches.
  const double gap = 6.0;
  sc.parts = {
      part_at(150.0, 120.0, 0.0, kRed, 1.0),    part_at(150.0 + side + gap, 120.0, 0.0, kBlue, 1.0),
      part_at(100.0, 250.0, 0.0, kYellow, 1.0), part_at(100.0, 250.0 + side + gap, 0.0, kRed, 1.0),
      part_at(300.0, 330.0, 0.0, kBlue, 1.0),   part_at(300.0 + side, 330.0, 0.0, kYellow, 1.0)};
  const BeltScene scene(sc);
  PartDetector detector;
  for (int f = 0; f < 40; ++f) {
    const SceneFrame frame = scene.render(f);
    const InputResult<PartDetection> d = detector.detect(frame.image);
    ASSERT_TRUE(d.has_value());
    if (f < 33) continue;
    ASSERT_EQ(d->parts.size(), 5u) << "frame " << f;
    for (std::size_t i = 0; i < 4; ++i) {
      const TruthPart& t = frame.parts[i];
      double distance = 0.0;
      const Part* p = nearest(*d, t.u_px, t.v_px, &distance);
      EXPECT_LT(distance, 0.68) << "frame " << f << " part " << i;
      EXPECT_EQ(p->shape, PartShape::kPart);
    }
    const double pair_u = (frame.parts[4].u_px + frame.parts[5].u_px) / 2.0;
    double distance = 0.0;
    const Part* merged = nearest(*d, pair_u, 330.0, &distance);
    EXPECT_LT(distance, 1.0);
    EXPECT_EQ(merged->shape, PartShape::kMerged);
    EXPECT_NEAR(merged->elongation, 2.0, 0.3);
    EXPECT_GT(merged->area_px, 1.5 * side * side);
  }
}

TEST(PartDetector, NoiseSpecksAreRejectedAndPartsAtTheBorderFlaggedPartial) {
  BeltSceneConfig sc;
  sc.duration_s = 3.0;
  sc.belt_speed_px_s = 30.0;
  ScenePart speck = part_at(300.0, 200.0, 0.0, kRed, 1.0);
  speck.side_px = 5.0;  // 3.7 mm: dirt, not a part
  // About half out at the left border (centre from u = -3 to 6 over the checked frames), and
  // cut by the bottom of the frame, where the belt runs to the edge.
  sc.belt_bottom = 1.0;
  sc.parts = {speck, part_at(2.0 - 30.0 * 1.2, 200.0, 0.0, kYellow, 1.0),
              part_at(450.0, 475.0, 0.0, kRed, 1.0)};
  const BeltScene scene(sc);
  PartDetector detector;
  for (int f = 0; f < 40; ++f) {
    const SceneFrame frame = scene.render(f);
    const InputResult<PartDetection> d = detector.detect(frame.image);
    ASSERT_TRUE(d.has_value());
    if (f < 33) continue;
    EXPECT_GE(d->rejected_small, 1) << "frame " << f;
    double distance = 0.0;
    nearest(*d, frame.parts[0].u_px, frame.parts[0].v_px, &distance);
    EXPECT_GT(distance, 20.0) << "the speck is not a part";
    ASSERT_EQ(d->parts.size(), 2u) << "frame " << f;
    for (std::size_t i = 1; i < 3; ++i) {
      const TruthPart& t = frame.parts[i];
      const Part* p = nearest(*d, t.u_px, t.v_px, &distance);
      EXPECT_TRUE(p->partial) << "frame " << f << " part " << i;
      EXPECT_FALSE(t.whole);
      EXPECT_EQ(p->shape, PartShape::kPart);
      // What is visible lies inside, so the centroid is pulled in from the border.
      EXPECT_LT(distance, 27.2 / 2.0);
    }
    EXPECT_GT(nearest(*d, frame.parts[1].u_px, 200.0)->u_px, frame.parts[1].u_px + 2.0);
    EXPECT_LT(nearest(*d, frame.parts[2].u_px, frame.parts[2].v_px)->v_px,
              frame.parts[2].v_px - 2.0);
  }
}

TEST(PartDetector, ASlowBrightnessChangeOnAnEmptyBeltMakesNoParts) {
  BeltSceneConfig sc;
  sc.brightness_gain_per_s = 0.04;  // 16 % brighter over the run
  sc.duration_s = 5.0;
  const BeltScene scene(sc);
  PartDetector detector;
  for (int f = 0; f < 120; ++f) {
    const InputResult<PartDetection> d = detector.detect(scene.render(f).image);
    ASSERT_TRUE(d.has_value());
    EXPECT_TRUE(d->parts.empty()) << "frame " << f;
  }
}

TEST(PartDetector, RefusesBadFramesWithAClearError) {
  PartDetector detector;
  const auto refused = [&](const cv::Mat& frame, InputErrorCode code, const std::string& text) {
    const InputResult<PartDetection> d = detector.detect(frame);
    ASSERT_FALSE(d.has_value());
    EXPECT_EQ(d.error().code, code) << d.error().message;
    EXPECT_NE(d.error().message.find(text), std::string::npos) << d.error().message;
  };
  refused(cv::Mat(), InputErrorCode::kEmptyFrame, "empty");
  refused(cv::Mat::zeros(480, 640, CV_8UC1), InputErrorCode::kWrongFrameType, "CV_8UC3");
  refused(cv::Mat::zeros(480, 640, CV_8UC4), InputErrorCode::kWrongFrameType, "CV_8UC3");
  refused(cv::Mat::zeros(480, 640, CV_16UC3), InputErrorCode::kWrongFrameType, "CV_8UC3");
  // 60 px wide: a part would be 2.6 px across.
  refused(cv::Mat::zeros(45, 60, CV_8UC3), InputErrorCode::kFrameTooSmall, "60x45");
  EXPECT_EQ(detector.frames_seen(), 0u);

  ASSERT_TRUE(detector.detect(cv::Mat(480, 640, CV_8UC3, cv::Scalar(70, 74, 72))).has_value());
  refused(cv::Mat::zeros(240, 320, CV_8UC3), InputErrorCode::kFrameSizeChanged,
          "from 640x480 to 320x240");
  EXPECT_EQ(detector.frames_seen(), 1u);
  detector.reset();
  EXPECT_TRUE(detector.detect(cv::Mat::zeros(240, 320, CV_8UC3)).has_value());
  EXPECT_NEAR(detector.part_side_px(), 13.6, 1e-9);
}

TEST(PartDetector, RefusesInconsistentSettings) {
  const auto refused = [](auto change) {
    PartDetectorConfig c;
    change(c);
    EXPECT_THROW(PartDetector{c}, std::invalid_argument);
  };
  refused([](PartDetectorConfig& c) { c.part_side_mm = 0.0; });
  refused([](PartDetectorConfig& c) { c.px_per_mm = -1.0; });
  refused([](PartDetectorConfig& c) { c.reference_width_px = 0; });
  refused([](PartDetectorConfig& c) { c.max_area_ratio = 0.4; });
  refused([](PartDetectorConfig& c) { c.min_partial_area_ratio = 0.0; });
  refused([](PartDetectorConfig& c) { c.max_elongation = 0.9; });
  refused([](PartDetectorConfig& c) { c.border_margin_px = -1; });
  refused([](PartDetectorConfig& c) { c.motion.mixtures = 0; });
}

}  // namespace
}  // namespace relay::conveyor

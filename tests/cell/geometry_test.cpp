#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "non_finite.hpp"
#include "relay/cell/base_angle.hpp"
#include "relay/cell/paper_cell.hpp"
#include "relay/cell/pixel_scale.hpp"
#include "relay/cell/work_volume.hpp"

namespace relay::cell {
namespace {

using test::kInf;
using test::kNaN;

TEST(PixelScale, ConvertsPointsAndLengthsBothWays) {
  const PixelScale scale(paper::kPxPerMm640);
  EXPECT_DOUBLE_EQ(scale.to_mm(136.0), 100.0);
  EXPECT_DOUBLE_EQ(scale.to_px(100.0), 136.0);
  const PlanePoint plane = scale.to_plane({272.0, 68.0});
  EXPECT_DOUBLE_EQ(plane.x_mm, 200.0);
  EXPECT_DOUBLE_EQ(plane.y_mm, 50.0);
  const ImagePoint back = scale.to_image(plane);
  EXPECT_DOUBLE_EQ(back.u_px, 272.0);
  EXPECT_DOUBLE_EQ(back.v_px, 68.0);
}

TEST(PixelScale, FromMarksIsPixelDistanceOverKnownDistance) {
  const auto scale =
      PixelScale::from_marks({100.0, 50.0}, {100.0 + 3.0 * 45.6, 50.0 + 4.0 * 45.6}, 200.0);
  ASSERT_TRUE(scale.has_value()) << scale.error().message;
  EXPECT_NEAR(scale->px_per_mm(), 5.0 * 45.6 / 200.0, 1e-12);
}

TEST(PixelScale, AtAnotherWidthScalesWithTheFrameWidth) {
  const PixelScale scale(paper::kPxPerMm640);
  EXPECT_NEAR(scale.at_width(640.0, 1280.0).px_per_mm(), 2.72, 1e-12);
  EXPECT_NEAR(scale.at_width(640.0, 320.0).px_per_mm(), 0.68, 1e-12);
  EXPECT_NEAR(scale.at_width(640.0, 640.0).px_per_mm(), 1.36, 1e-12);
}

TEST(PixelScale, RefusesNonFiniteAndNonPositiveValues) {
  EXPECT_THROW((void)PixelScale{0.0}, std::invalid_argument);
  EXPECT_THROW((void)PixelScale{-1.36}, std::invalid_argument);
  EXPECT_THROW((void)PixelScale{kNaN}, std::invalid_argument);
  EXPECT_THROW((void)PixelScale{kInf}, std::invalid_argument);
  const PixelScale scale(1.36);
  EXPECT_THROW((void)scale.at_width(0.0, 320.0), std::invalid_argument);
  EXPECT_THROW((void)scale.at_width(640.0, -320.0), std::invalid_argument);
  EXPECT_THROW((void)scale.at_width(640.0, kNaN), std::invalid_argument);
  try {
    PixelScale bad(-2.0);
    FAIL() << "a negative scale was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("px_per_mm"), std::string::npos) << error.what();
  }
}

TEST(PixelScale, FromMarksRefusesDegenerateMarks) {
  auto same = PixelScale::from_marks({10.0, 10.0}, {10.0, 10.0}, 50.0);
  ASSERT_FALSE(same.has_value());
  EXPECT_EQ(same.error().code, CellErrorCode::kZeroLength);
  auto zero = PixelScale::from_marks({10.0, 10.0}, {110.0, 10.0}, 0.0);
  ASSERT_FALSE(zero.has_value());
  EXPECT_EQ(zero.error().code, CellErrorCode::kNotPositive);
  auto negative = PixelScale::from_marks({10.0, 10.0}, {110.0, 10.0}, -5.0);
  ASSERT_FALSE(negative.has_value());
  EXPECT_EQ(negative.error().code, CellErrorCode::kNotPositive);
  auto nan = PixelScale::from_marks({kNaN, 10.0}, {110.0, 10.0}, 50.0);
  ASSERT_FALSE(nan.has_value());
  EXPECT_EQ(nan.error().code, CellErrorCode::kNonFinite);
  auto inf = PixelScale::from_marks({10.0, 10.0}, {110.0, 10.0}, kInf);
  ASSERT_FALSE(inf.has_value());
  EXPECT_EQ(inf.error().code, CellErrorCode::kNonFinite);
}

TEST(WorkVolume, IsStrictOnEverySide) {
  const WorkVolume volume(100.0, 300.0, 50.0, 120.0);
  EXPECT_TRUE(volume.contains(PlanePoint{200.0, 80.0}));
  EXPECT_TRUE(volume.contains(PlanePoint{100.001, 119.999}));
  EXPECT_FALSE(volume.contains(PlanePoint{100.0, 80.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{300.0, 80.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{200.0, 50.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{200.0, 120.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{99.0, 80.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{200.0, 121.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{kNaN, 80.0}));
  EXPECT_FALSE(volume.contains(PlanePoint{200.0, kNaN}));
}

TEST(WorkVolume, FromPixelsAndPixelTestAgreeWithMillimetres) {
  const PixelScale scale(1.36);
  const WorkVolume volume = WorkVolume::from_pixels({544.0, 68.0}, {136.0, 204.0}, scale);
  EXPECT_DOUBLE_EQ(volume.x_min_mm(), 100.0);
  EXPECT_DOUBLE_EQ(volume.x_max_mm(), 400.0);
  EXPECT_DOUBLE_EQ(volume.y_min_mm(), 50.0);
  EXPECT_DOUBLE_EQ(volume.y_max_mm(), 150.0);
  EXPECT_TRUE(volume.contains(ImagePoint{300.0, 120.0}, scale));
  EXPECT_FALSE(volume.contains(ImagePoint{136.0, 120.0}, scale));
}

TEST(WorkVolume, RefusesBadBounds) {
  EXPECT_THROW(WorkVolume(100.0, 100.0, 0.0, 10.0), std::invalid_argument);
  EXPECT_THROW(WorkVolume(200.0, 100.0, 0.0, 10.0), std::invalid_argument);
  EXPECT_THROW(WorkVolume(0.0, 10.0, 5.0, -5.0), std::invalid_argument);
  EXPECT_THROW(WorkVolume(kNaN, 10.0, 0.0, 10.0), std::invalid_argument);
  EXPECT_THROW(WorkVolume(0.0, kInf, 0.0, 10.0), std::invalid_argument);
}

TEST(WorkVolume, CrossingOfAMovingPartIsTheOpenIntervalInside) {
  const WorkVolume volume(100.0, 300.0, 50.0, 120.0);
  const PartMotion part{10.0, {0.0, 80.0}, {20.0, 0.0}};
  const auto inside = volume.crossing(part);
  ASSERT_TRUE(inside.has_value());
  EXPECT_NEAR(inside->begin_s, 15.0, 1e-12);
  EXPECT_NEAR(inside->end_s, 25.0, 1e-12);
  EXPECT_FALSE(volume.contains(part.position_at(inside->begin_s - 1e-6)));
  EXPECT_TRUE(volume.contains(part.position_at(inside->begin_s + 1e-6)));
  EXPECT_TRUE(volume.contains(part.position_at(inside->end_s - 1e-6)));
  EXPECT_FALSE(volume.contains(part.position_at(inside->end_s + 1e-6)));

  // Diagonal path: the later entry and the earlier exit of the two axes.
  const auto diagonal = volume.crossing(PartMotion{0.0, {0.0, 0.0}, {100.0, 50.0}});
  ASSERT_TRUE(diagonal.has_value());
  EXPECT_NEAR(diagonal->begin_s, 1.0, 1e-12);
  EXPECT_NEAR(diagonal->end_s, 2.4, 1e-12);
}

TEST(WorkVolume, CrossingOfMissesAndRestingParts) {
  const WorkVolume volume(100.0, 300.0, 50.0, 120.0);
  EXPECT_FALSE(volume.crossing(PartMotion{0.0, {0.0, 130.0}, {20.0, 0.0}}).has_value());
  EXPECT_FALSE(volume.crossing(PartMotion{0.0, {0.0, 120.0}, {20.0, 0.0}}).has_value());
  EXPECT_FALSE(volume.crossing(PartMotion{0.0, {50.0, 80.0}, {0.0, 0.0}}).has_value());
  EXPECT_FALSE(volume.crossing(PartMotion{0.0, {kNaN, 80.0}, {20.0, 0.0}}).has_value());
  const auto resting = volume.crossing(PartMotion{0.0, {200.0, 80.0}, {0.0, 0.0}});
  ASSERT_TRUE(resting.has_value());
  EXPECT_TRUE(std::isinf(resting->begin_s) && resting->begin_s < 0.0);
  EXPECT_TRUE(std::isinf(resting->end_s) && resting->end_s > 0.0);
}

TEST(BaseAngle, CounterClockwiseSeenFromAboveIsPositive) {
  const ImagePoint a{100.0, 100.0};
  const ImagePoint c{200.0, 100.0};  // home along +u
  // Up the image (smaller v) is counter-clockwise seen from above.
  auto up = base_angle(a, c, ImagePoint{100.0, 0.0});
  ASSERT_TRUE(up.has_value());
  EXPECT_NEAR(up->signed_deg, 90.0, 1e-12);
  EXPECT_NEAR(up->magnitude_deg, 90.0, 1e-12);
  auto down = base_angle(a, c, ImagePoint{100.0, 200.0});
  ASSERT_TRUE(down.has_value());
  EXPECT_NEAR(down->signed_deg, -90.0, 1e-12);
  EXPECT_NEAR(down->magnitude_deg, 90.0, 1e-12);
  auto diagonal = base_angle(a, c, ImagePoint{150.0, 50.0});
  ASSERT_TRUE(diagonal.has_value());
  EXPECT_NEAR(diagonal->signed_deg, 45.0, 1e-12);
  auto behind = base_angle(a, c, ImagePoint{0.0, 100.0});
  ASSERT_TRUE(behind.has_value());
  EXPECT_DOUBLE_EQ(behind->signed_deg, 180.0);
}

TEST(BaseAngle, IsRelativeToTheHomeDirection) {
  const ImagePoint a{100.0, 100.0};
  // Home points up the image; a pick to the right is a clockwise turn of 90 degrees.
  auto right = base_angle(a, ImagePoint{100.0, 20.0}, ImagePoint{180.0, 100.0});
  ASSERT_TRUE(right.has_value());
  EXPECT_NEAR(right->signed_deg, -90.0, 1e-12);
  // Image and plane frames give the same angle: the plane frame is the image scaled.
  const PixelScale scale(1.36);
  auto plane =
      base_angle(scale.to_plane(a), scale.to_plane({100.0, 20.0}), scale.to_plane({180.0, 100.0}));
  ASSERT_TRUE(plane.has_value());
  EXPECT_NEAR(plane->signed_deg, right->signed_deg, 1e-12);
}

TEST(BaseAngle, RefusesZeroLengthVectorsAndNonFinitePoints) {
  const ImagePoint a{100.0, 100.0};
  auto no_home = base_angle(a, a, ImagePoint{150.0, 50.0});
  ASSERT_FALSE(no_home.has_value());
  EXPECT_EQ(no_home.error().code, CellErrorCode::kZeroLength);
  EXPECT_NE(no_home.error().message.find("home"), std::string::npos);
  auto no_pick = base_angle(a, ImagePoint{200.0, 100.0}, a);
  ASSERT_FALSE(no_pick.has_value());
  EXPECT_EQ(no_pick.error().code, CellErrorCode::kZeroLength);
  EXPECT_NE(no_pick.error().message.find("pick"), std::string::npos);
  auto nan = base_angle(a, ImagePoint{200.0, kNaN}, ImagePoint{150.0, 50.0});
  ASSERT_FALSE(nan.has_value());
  EXPECT_EQ(nan.error().code, CellErrorCode::kNonFinite);
  auto inf = base_angle(PlanePoint{0.0, 0.0}, PlanePoint{1.0, 0.0}, PlanePoint{kInf, 0.0});
  ASSERT_FALSE(inf.has_value());
  EXPECT_EQ(inf.error().code, CellErrorCode::kNonFinite);
}

}  // namespace
}  // namespace relay::cell

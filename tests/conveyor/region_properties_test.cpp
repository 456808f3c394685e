#include "relay/conveyor/region_properties.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::conveyor {
namespace {

// A filled square of `side_px` centred at (u, v), turned by angle_deg (+u towards +v): every
// pixel whose centre lies inside. (OpenCV's polygon fill also takes pixels the outline only
// touches, which makes a square a pixel wider and shifts it by up to half a pixel.)
cv::Mat square_mask(cv::Size size, double u, double v, double side_px, double angle_deg) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  const double a = angle_deg * std::numbers::pi / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const double dx = x - u, dy = y - v;
      // Into the square's own axes.
      const double along = dx * c + dy * s;
      const double across = -dx * s + dy * c;
      if (std::abs(along) < side_px / 2.0 && std::abs(across) < side_px / 2.0) {
        mask.at<uchar>(y, x) = 255;
      }
    }
  }
  return mask;
}

// Difference of two angles modulo `period`, in [-period / 2, period / 2).
double angle_diff(double a, double b, double period) {
  return std::remainder(a - b, period);
}

TEST(RegionProperties, CentroidOfASquareIsItsCentreWithinWhatTheMaskResolves) {
  // Positions off the pixel grid. A binary mask of an axis-aligned square moves in whole pixels,
  // so its centroid is within half a pixel; a turned square's edges cross the pixels at every
  // phase, and its centroid resolves a small fraction of a pixel.
  for (const double u : {40.0, 40.25, 40.5, 41.7}) {
    for (const double v : {30.0, 30.4, 31.9}) {
      const RegionProperties straight = measure_region(square_mask({100, 80}, u, v, 27.2, 0.0));
      EXPECT_LE(std::abs(straight.u_px - u), 0.5 + 1e-9) << u << "," << v;
      EXPECT_LE(std::abs(straight.v_px - v), 0.5 + 1e-9) << u << "," << v;
      EXPECT_NEAR(straight.area_px, 27.2 * 27.2, 2 * 27.2 + 1);
      for (const double angle : {-27.0, 13.0, 30.0}) {
        const RegionProperties turned = measure_region(square_mask({100, 80}, u, v, 27.2, angle));
        EXPECT_NEAR(turned.u_px, u, 0.15) << u << "," << v << " at " << angle;
        EXPECT_NEAR(turned.v_px, v, 0.15) << u << "," << v << " at " << angle;
      }
    }
  }
}

TEST(RegionProperties, OffsetMovesTheCentroidIntoFrameCoordinates) {
  const cv::Mat mask = square_mask({60, 60}, 30.0, 30.0, 20.0, 0.0);
  const RegionProperties r = measure_region(mask, cv::Point(100, 200));
  EXPECT_NEAR(r.u_px, 130.0, 0.1);
  EXPECT_NEAR(r.v_px, 230.0, 0.1);
}

TEST(RegionProperties, OrientationOfATurnedSquareModuloNinetyDegrees) {
  // 60 and 100 degrees look like -30 and 10: a square repeats every 90 degrees.
  for (const double angle : {-44.0, -40.0, -20.0, 0.0, 7.5, 30.0, 44.0, 60.0, 100.0}) {
    for (const double side : {13.6, 27.2, 54.4}) {
      const cv::Mat mask = square_mask({120, 120}, 60.3, 59.6, side, angle);
      const RegionProperties r = measure_region(mask);
      const double tolerance_deg = side < 20.0 ? 3.0 : 1.0;
      EXPECT_NEAR(angle_diff(r.square_orientation_deg, angle, 90.0), 0.0, tolerance_deg)
          << "angle " << angle << " side " << side << " measured " << r.square_orientation_deg;
      EXPECT_GE(r.square_orientation_deg, -45.0);
      EXPECT_LT(r.square_orientation_deg, 45.0);
      EXPECT_GT(r.squareness, 0.8) << angle << " " << side;
      // What the brief's second-order moments would give: nothing, at every angle.
      EXPECT_NEAR(r.elongation, 1.0, 0.05) << angle << " " << side;
    }
  }
}

TEST(RegionProperties, ADiscHasNoSquarenessAndTwoSquaresAreElongated) {
  cv::Mat disc = cv::Mat::zeros(80, 80, CV_8UC1);
  cv::circle(disc, {40, 40}, 15, cv::Scalar(255), cv::FILLED);
  const RegionProperties d = measure_region(disc);
  EXPECT_LT(d.squareness, 0.1);
  EXPECT_NEAR(d.elongation, 1.0, 0.05);

  // Two 27 px squares side by side along a line at 30 degrees: a 2:1 blob.
  cv::Mat pair = square_mask({160, 160}, 80.0 - 13.6 * std::cos(std::numbers::pi / 6),
                             80.0 - 13.6 * std::sin(std::numbers::pi / 6), 27.2, 30.0);
  pair |= square_mask({160, 160}, 80.0 + 13.6 * std::cos(std::numbers::pi / 6),
                      80.0 + 13.6 * std::sin(std::numbers::pi / 6), 27.2, 30.0);
  const RegionProperties p = measure_region(pair);
  EXPECT_NEAR(p.elongation, 2.0, 0.1);
  EXPECT_NEAR(angle_diff(p.major_axis_deg, 30.0, 180.0), 0.0, 1.0);
  EXPECT_NEAR(p.u_px, 80.0, 0.2);
  EXPECT_NEAR(p.v_px, 80.0, 0.2);
}

TEST(RegionProperties, EmptyMaskGivesZeroAreaAndOtherTypesAreRefused) {
  EXPECT_EQ(measure_region(cv::Mat::zeros(10, 10, CV_8UC1)).area_px, 0.0);
  EXPECT_EQ(measure_region(cv::Mat()).area_px, 0.0);
  EXPECT_THROW(measure_region(cv::Mat::zeros(10, 10, CV_32F)), std::invalid_argument);
  EXPECT_THROW(measure_region(cv::Mat::zeros(10, 10, CV_8UC3)), std::invalid_argument);
}

}  // namespace
}  // namespace relay::conveyor

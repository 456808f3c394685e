#include "relay/conveyor/region_properties.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::conveyor {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// Wraps to [-period / 2, period / 2).
double wrap_deg(double angle_deg, double period_deg) {
  double a = std::fmod(angle_deg + period_deg / 2.0, period_deg);
  if (a < 0.0) a += period_deg;
  return a - period_deg / 2.0;
}

}  // namespace

RegionProperties measure_region(const cv::Mat& mask, cv::Point offset) {
  if (mask.type() != CV_8UC1) {
    throw std::invalid_argument("measure_region: mask must be CV_8UC1");
  }
  RegionProperties r;
  if (mask.empty()) return r;
  const cv::Moments m = cv::moments(mask, true);
  if (m.m00 <= 0.0) return r;
  r.area_px = m.m00;
  const double centre_u = m.m10 / m.m00;
  const double centre_v = m.m01 / m.m00;
  r.u_px = centre_u + offset.x;
  r.v_px = centre_v + offset.y;

  const double trace = m.mu20 + m.mu02;
  const double spread = std::hypot(m.mu20 - m.mu02, 2.0 * m.mu11);
  const double major = (trace + spread) / 2.0;
  const double minor = (trace - spread) / 2.0;
  r.elongation = minor > 0.0 ? std::sqrt(major / minor) : std::numeric_limits<double>::infinity();
  r.major_axis_deg = wrap_deg(0.5 * std::atan2(2.0 * m.mu11, m.mu20 - m.mu02) * kDegPerRad, 180.0);

  // OpenCV's moments stop at the third order, and the fourth-order harmonic is what sees a
  // square's corners: sum (z - c)^4 over the pixels, z = u + i v.
  double re = 0.0;
  double im = 0.0;
  for (int y = 0; y < mask.rows; ++y) {
    const uchar* row = mask.ptr<uchar>(y);
    const double dy = y - centre_v;
    const double dy2 = dy * dy;
    for (int x = 0; x < mask.cols; ++x) {
      if (row[x] == 0) continue;
      const double dx = x - centre_u;
      const double dx2 = dx * dx;
      re += dx2 * dx2 - 6.0 * dx2 * dy2 + dy2 * dy2;
      im += 4.0 * dx * dy * (dx2 - dy2);
    }
  }
  // An axis-aligned square gives a negative real sum of -A^3 / 60; turning the square by theta
  // turns the sum by 4 theta.
  r.square_orientation_deg =
      wrap_deg((std::atan2(im, re) - std::numbers::pi) / 4.0 * kDegPerRad, 90.0);
  r.squareness = std::hypot(re, im) * 60.0 / (m.m00 * m.m00 * m.m00);
  return r;
}

}  // namespace relay::conveyor

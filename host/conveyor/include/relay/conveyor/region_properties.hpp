#pragma once

// Region properties of one binary blob from its image moments: area, sub-pixel centroid, the
// elongation and major axis of the second-order central moments, and the orientation of a
// square from the fourth-order ones.
#include <opencv2/core/mat.hpp>

namespace relay::conveyor {

struct RegionProperties {
  double area_px = 0.0;  // m00
  double u_px = 0.0;     // m10 / m00 + offset
  double v_px = 0.0;     // m01 / m00 + offset
  double elongation = 1.0;
  // Direction of the major axis, [-90, 90) degrees; meaningless when elongation is close to 1.
  double major_axis_deg = 0.0;
  // Square edge direction modulo 90 degrees, [-45, 45), from arg(sum (z - c)^4) with
  // z = u + i v, which turns four times as fast as the shape.
  double square_orientation_deg = 0.0;
  // |sum (z - c)^4| relative to that of a filled square of the same area (A^3 / 60).
  double squareness = 0.0;
};

// `mask`: CV_8UC1, nonzero = blob. `offset` is added to the centroid (the mask's position in the
// frame). An empty blob gives area 0 and zeros elsewhere. Throws std::invalid_argument for another
// mask type.
RegionProperties measure_region(const cv::Mat& mask, cv::Point offset = {});

}  // namespace relay::conveyor

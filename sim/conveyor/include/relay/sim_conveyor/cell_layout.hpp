#pragma once

#include "relay/cell/cell_points.hpp"
#include "relay/cell/paper_cell.hpp"

namespace relay::sim_conveyor {

// The simulator draws the cell in the conventions of relay::cell: image points in pixels, u right
// and v down, pixel (col, row) standing for the point u = col, v = row (what image moments
// measure); the cell plane in millimetres, x_mm = u_px / px_per_mm and y_mm = v_px / px_per_mm.
using PointPx = cell::ImagePoint;
using PointMm = cell::PlanePoint;

// The paper's camera sees 1.36 px/mm at 640x480; the same camera at another resolution scales it
// by width / 640 (2.72 at 1280x720, 0.68 at 320x240), so every view is 470.6 mm wide and
// 1280x720 is the shorter one (264.7 mm against 352.9 mm).
inline constexpr double kPxPerMmAt640 = cell::paper::kPxPerMm640;

constexpr double px_per_mm(int image_width_px) {
  return kPxPerMmAt640 * image_width_px / cell::paper::kCalibrationWidthPx;
}

constexpr PointMm to_mm(PointPx p, int image_width_px) {
  return {p.u_px / px_per_mm(image_width_px), p.v_px / px_per_mm(image_width_px)};
}

constexpr PointPx to_px(PointMm p, int image_width_px) {
  return {p.x_mm * px_per_mm(image_width_px), p.y_mm * px_per_mm(image_width_px)};
}

// The paper's fixed points (Table 1) at 640x480: A the robot's base centre, C a point on the arm
// in its home position, D the target bin.
inline constexpr PointPx kRobotBaseA640 = cell::paper::kBaseA640;
inline constexpr PointPx kArmHomeC640 = cell::paper::kHomeC640;
inline constexpr PointPx kTargetBinD640 = cell::paper::kBinD640;

}  // namespace relay::sim_conveyor

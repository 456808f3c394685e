#include "relay/cell/base_angle.hpp"

#include <cmath>
#include <numbers>

namespace relay::cell {
namespace {

// Shorter than this (px or mm) a vector has no usable direction: at 1e-9 the angle would be
// decided by rounding.
constexpr double kMinLength = 1e-9;

CellResult<BaseAngle> angle_between(double ax, double ay, double cx, double cy, double px,
                                    double py) {
  if (!std::isfinite(ax) || !std::isfinite(ay) || !std::isfinite(cx) || !std::isfinite(cy) ||
      !std::isfinite(px) || !std::isfinite(py)) {
    return cell_error(CellErrorCode::kNonFinite, "base angle: a point is not finite");
  }
  // Seen from above the image's down-pointing second axis is reversed.
  const double home_x = cx - ax;
  const double home_y = -(cy - ay);
  const double pick_x = px - ax;
  const double pick_y = -(py - ay);
  if (std::hypot(home_x, home_y) < kMinLength) {
    return cell_error(CellErrorCode::kZeroLength,
                      "base angle: home point C coincides with base A, no home direction");
  }
  if (std::hypot(pick_x, pick_y) < kMinLength) {
    return cell_error(CellErrorCode::kZeroLength,
                      "base angle: pick point P coincides with base A, no pick direction");
  }
  const double cross = home_x * pick_y - home_y * pick_x;
  const double dot = home_x * pick_x + home_y * pick_y;
  double signed_deg = std::atan2(cross, dot) * 180.0 / std::numbers::pi;
  if (signed_deg == -180.0) signed_deg = 180.0;  // keep the interval (-180, 180]
  return BaseAngle{signed_deg, std::abs(signed_deg)};
}

}  // namespace

CellResult<BaseAngle> base_angle(ImagePoint base_a, ImagePoint home_c, ImagePoint pick_p) {
  return angle_between(base_a.u_px, base_a.v_px, home_c.u_px, home_c.v_px, pick_p.u_px,
                       pick_p.v_px);
}

CellResult<BaseAngle> base_angle(PlanePoint base_a, PlanePoint home_c, PlanePoint pick_p) {
  return angle_between(base_a.x_mm, base_a.y_mm, home_c.x_mm, home_c.y_mm, pick_p.x_mm,
                       pick_p.y_mm);
}

}  // namespace relay::cell

#include "relay/cell/pick_target.hpp"

#include <cmath>
#include <numbers>

namespace relay::cell {

CellResult<PickTarget> pick_target(const CellLayout& layout, const PlanarArm& arm,
                                   PlanePoint pick) {
  const PlanePoint base = layout.base_a();
  CellResult<BaseAngle> angle = base_angle(base, layout.home_c(), pick);
  if (!angle) return Unexpected<CellError>(angle.error());
  const double radial_mm = distance_mm(base, pick);
  // The pick point lies on the belt plane, height 0.
  CellResult<ArmSolutions> solutions =
      arm.inverse(ArmPlanePoint{radial_mm / 1000.0, 0.0}, angle->signed_deg);
  if (!solutions) return Unexpected<CellError>(solutions.error());
  return PickTarget{*angle, radial_mm, *solutions};
}

PlanePoint reached_point(const CellLayout& layout, const PlanarArm& arm,
                         const JointAngles& joints) {
  const PlanePoint base = layout.base_a();
  const PlanePoint home = layout.home_c();
  // Directions seen from above (second axis up); the plane frame's y points down.
  const double home_rad = std::atan2(-(home.y_mm - base.y_mm), home.x_mm - base.x_mm);
  const double heading_rad = home_rad + joints.base_deg * std::numbers::pi / 180.0;
  const double radial_mm = arm.forward(joints).radial_m * 1000.0;
  return {base.x_mm + radial_mm * std::cos(heading_rad),
          base.y_mm - radial_mm * std::sin(heading_rad)};
}

}  // namespace relay::cell

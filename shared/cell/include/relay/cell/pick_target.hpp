#pragma once

#include "relay/cell/base_angle.hpp"
#include "relay/cell/cell_error.hpp"
#include "relay/cell/cell_layout.hpp"
#include "relay/cell/planar_arm.hpp"

namespace relay::cell {

// The joint targets for a point on the belt: the base angle between A->C and A->P, then the
// shoulder and elbow for the radial distance |A->P| (mm to m) at the belt's height.
struct PickTarget {
  BaseAngle base_angle;
  double radial_mm = 0.0;
  ArmSolutions solutions;
};

// Errors of base_angle (P on A) and of PlanarArm::inverse (out of reach). The work volume is not
// checked here: the caller decides whether a point outside it may still be picked.
CellResult<PickTarget> pick_target(const CellLayout& layout, const PlanarArm& arm, PlanePoint pick);

// The forward direction: where on the belt plane (seen from the camera) the pick point of a pose
// is, whatever its height.
PlanePoint reached_point(const CellLayout& layout, const PlanarArm& arm, const JointAngles& joints);

}  // namespace relay::cell

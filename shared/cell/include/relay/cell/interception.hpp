#pragma once

#include "relay/cell/cell_error.hpp"
#include "relay/cell/cell_layout.hpp"
#include "relay/cell/cell_points.hpp"
#include "relay/cell/part_motion.hpp"
#include "relay/cell/planar_arm.hpp"

namespace relay::cell {

struct InterceptionOptions {
  // Forward scan step. A window in which the arm could meet the part that is shorter than this
  // (one that opens and closes again between two samples) can be missed; at the paper's 17 mm/s
  // 10 ms is 0.17 mm of belt.
  double scan_step_s = 0.01;
  // Bisection stops when the earliest time is bracketed this tightly.
  double tolerance_s = 1e-4;
  // How far past now to look when the part stays in the work volume longer (a part at rest).
  double horizon_s = 120.0;
};

struct Interception {
  double time_s = 0.0;  // when the arm and the part meet, >= now
  PlanePoint point;
  ImagePoint point_px;
  ArmSolution solution;        // within the limits
  double travel_time_s = 0.0;  // <= time_s - now: the arm is there when the part arrives
};

// The earliest time t >= now at which the arm, every joint at its speed limit from `current`,
// reaches the part's predicted position p(t) inside the work volume.
//
// Method: the work volume's crossing() bounds the times the part is inside. A forward scan in
// scan_step_s steps evaluates slack(t) = travel_time(current -> IK(p(t))) - (t - now), using the
// faster solution within the limits; the first sample with slack <= 0 ends the scan, and
// bisection between it and the sample before (slack > 0 or no solution) narrows the time to
// tolerance_s. The time returned is always a feasible one (the upper end of the bracket), so the
// arm never arrives late by the bisection's error; it may be up to tolerance_s later than the
// exact earliest time. slack is continuous while the solution stays on one elbow branch and
// within its limits; where it jumps (a branch ceases to be valid), the bisection finds the jump.
//
// Refusals: kNonFinite / kNotPositive for bad input or options; kOutsideWorkVolume when the
// path never enters the work volume; kLeavesWorkVolume when the part has left it already or
// leaves it before the arm could get there although some of its path inside is reachable;
// kNoReachableSolution when no point of its path inside (up to the horizon) is reachable within
// the joint limits.
CellResult<Interception> plan_interception(const PartMotion& part, const JointAngles& current,
                                           double now_s, const CellLayout& layout,
                                           const PlanarArm& arm,
                                           const InterceptionOptions& options = {});

}  // namespace relay::cell

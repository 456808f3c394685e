#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "relay/cell/cell_error.hpp"
#include "relay/cell/paper_cell.hpp"

namespace relay::cell {

enum class Joint : std::uint8_t { kBase, kShoulder, kElbow };
std::string_view to_string(Joint joint);

// Which of the two 2R solutions: the elbow above or below the line from shoulder to target.
enum class Elbow : std::uint8_t { kUp, kDown };
std::string_view to_string(Elbow elbow);

// Inclusive joint range in degrees.
struct JointRange {
  double min_deg = -180.0;
  double max_deg = 180.0;

  bool contains(double angle_deg) const { return angle_deg >= min_deg && angle_deg <= max_deg; }
};

// The arm's joint angles.
//   base_deg: rotation about the vertical base axis from the home direction A->C,
//     counter-clockwise seen from above positive (the base angle of base_angle.hpp);
//   shoulder_deg: link 1 above the horizontal, in the arm's vertical plane (radial outwards,
//     up positive);
//   elbow_deg: link 2 relative to link 1's direction, the same sense; 0 is the arm stretched
//     out. Elbow up has elbow_deg < 0, elbow down elbow_deg > 0.
struct JointAngles {
  double base_deg = 0.0;
  double shoulder_deg = 0.0;
  double elbow_deg = 0.0;
};

// A point in the arm's vertical plane: radial_m from the base axis outwards, height_m above the
// belt plane.
struct ArmPlanePoint {
  double radial_m = 0.0;
  double height_m = 0.0;
};

struct ArmParams {
  double link1_m = paper::kLink1M;  // shoulder to elbow
  double link2_m = paper::kLink2M;  // elbow to the gripper's pick point
  // Shoulder axis above the belt plane. The paper's planar IK assumes 0: the belt is at the
  // shoulder's height.
  double shoulder_height_m = 0.0;
  JointRange base_range{-180.0, 180.0};
  // Link 1 never below the shoulder's horizontal: with the paper's height 0 the belt is there,
  // which rules out the elbow-down solution for belt targets.
  JointRange shoulder_range{0.0, 180.0};
  JointRange elbow_range{-180.0, 180.0};
  // The paper gives no joint speeds; 60 deg/s is a loaded hobby servo's order of magnitude.
  double base_speed_deg_s = 60.0;
  double shoulder_speed_deg_s = 60.0;
  double elbow_speed_deg_s = 60.0;
};

// Throws std::invalid_argument naming the field unless lengths and speeds are finite and > 0,
// the height is finite and >= 0, and every range is finite with min <= max.
void validate(const ArmParams& params);

struct ArmSolution {
  Elbow elbow = Elbow::kUp;
  JointAngles joints;
  std::optional<Joint> outside_limit;  // the first joint outside its range, if any

  bool within_limits() const { return !outside_limit.has_value(); }
};

struct ArmSolutions {
  ArmSolution elbow_up;
  ArmSolution elbow_down;
};

// Base rotation plus a planar 2R arm (shoulder, elbow) in the vertical plane the base turns.
class PlanarArm {
 public:
  // Throws std::invalid_argument when the parameters are not usable (see validate()).
  explicit PlanarArm(const ArmParams& params = {});

  const ArmParams& params() const { return params_; }
  double max_reach_m() const { return params_.link1_m + params_.link2_m; }
  double min_reach_m() const;  // |link1 - link2|

  // Where the pick point is for a shoulder and elbow angle (base_deg plays no part).
  ArmPlanePoint forward(const JointAngles& joints) const;

  // Both solutions for a target in the arm plane with the base at base_deg, each checked against
  // the limits. The base angle is moved by a full turn when that brings it inside base_range
  // (a range of [0, 360] takes -90 as 270). Refuses non-finite input (kNonFinite) and targets
  // farther than link1 + link2 (kBeyondReach) or nearer than |link1 - link2| (kInsideReach) from
  // the shoulder; on the boundary the two solutions coincide.
  CellResult<ArmSolutions> inverse(ArmPlanePoint target, double base_deg = 0.0) const;

  std::optional<Joint> outside_limit(const JointAngles& joints) const;

  // Every joint moves at its speed limit at the same time, so the move takes as long as the
  // slowest joint needs. The base does not wrap: it turns through the angles between.
  double travel_time_s(const JointAngles& from, const JointAngles& to) const;
  // The longest travel_time_s between two poses within the limits.
  double max_travel_time_s() const;

  // Of the solutions within the limits, the one reached soonest from `from`; kJointLimits with
  // each solution's offending joint when neither is.
  CellResult<ArmSolution> fastest_solution(const ArmSolutions& solutions,
                                           const JointAngles& from) const;

 private:
  ArmParams params_;
};

}  // namespace relay::cell

#include "relay/cell/planar_arm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include "non_finite.hpp"
#include "relay/cell/cell_layout.hpp"
#include "relay/cell/paper_cell.hpp"
#include "relay/cell/pick_target.hpp"

namespace relay::cell {
namespace {

using test::kNaN;

// Limits that never get in the way, for the pure kinematics.
ArmParams free_params(double shoulder_height_m = 0.0) {
  ArmParams params;
  params.shoulder_height_m = shoulder_height_m;
  params.shoulder_range = {-180.0, 180.0};
  return params;
}

double angle_difference_deg(double a_deg, double b_deg) {
  return std::abs(std::remainder(a_deg - b_deg, 360.0));
}

TEST(PlanarArm, ForwardKinematicsOfSimplePoses) {
  const PlanarArm arm(free_params(0.05));
  const ArmPlanePoint stretched = arm.forward({0.0, 0.0, 0.0});
  EXPECT_NEAR(stretched.radial_m, 0.26, 1e-15);
  EXPECT_NEAR(stretched.height_m, 0.05, 1e-15);
  const ArmPlanePoint up = arm.forward({0.0, 90.0, 0.0});
  EXPECT_NEAR(up.radial_m, 0.0, 1e-15);
  EXPECT_NEAR(up.height_m, 0.31, 1e-15);
  const ArmPlanePoint bent = arm.forward({0.0, 90.0, -90.0});  // link 2 horizontal, outwards
  EXPECT_NEAR(bent.radial_m, 0.14, 1e-15);
  EXPECT_NEAR(bent.height_m, 0.17, 1e-15);
}

class RoundTrip : public ::testing::TestWithParam<double> {};

// Random reachable targets made by forward kinematics: both IK solutions land on the target, and
// the one on the original's elbow side is the original pose.
TEST_P(RoundTrip, BothSolutionsReachRandomTargets) {
  const PlanarArm arm(free_params(GetParam()));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> shoulder(-170.0, 170.0);
  std::uniform_real_distribution<double> elbow_magnitude(2.0, 178.0);
  std::bernoulli_distribution up(0.5);
  for (int i = 0; i < 2000; ++i) {
    const JointAngles original{0.0, shoulder(rng), (up(rng) ? -1.0 : 1.0) * elbow_magnitude(rng)};
    const ArmPlanePoint target = arm.forward(original);
    const auto solutions = arm.inverse(target);
    ASSERT_TRUE(solutions.has_value()) << solutions.error().message;
    for (const ArmSolution* s : {&solutions->elbow_up, &solutions->elbow_down}) {
      const ArmPlanePoint reached = arm.forward(s->joints);
      EXPECT_NEAR(reached.radial_m, target.radial_m, 1e-12);
      EXPECT_NEAR(reached.height_m, target.height_m, 1e-12);
      EXPECT_TRUE(s->within_limits());
    }
    EXPECT_LT(solutions->elbow_up.joints.elbow_deg, 0.0);
    EXPECT_GT(solutions->elbow_down.joints.elbow_deg, 0.0);
    const ArmSolution& same_side =
        original.elbow_deg < 0.0 ? solutions->elbow_up : solutions->elbow_down;
    EXPECT_LT(angle_difference_deg(same_side.joints.shoulder_deg, original.shoulder_deg), 1e-8);
    EXPECT_NEAR(same_side.joints.elbow_deg, original.elbow_deg, 1e-8);
    // The two solutions mirror each other about the shoulder-to-target line.
    EXPECT_NEAR(solutions->elbow_up.joints.elbow_deg, -solutions->elbow_down.joints.elbow_deg,
                1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(ShoulderHeights, RoundTrip, ::testing::Values(0.0, 0.05, 0.2));

TEST(PlanarArm, ElbowUpHasTheElbowAboveTheLineToTheTarget) {
  const PlanarArm arm(free_params());
  const auto solutions = arm.inverse({0.158, 0.0});
  ASSERT_TRUE(solutions.has_value());
  const double up_elbow_height =
      0.12 * std::sin(solutions->elbow_up.joints.shoulder_deg * std::numbers::pi / 180.0);
  const double down_elbow_height =
      0.12 * std::sin(solutions->elbow_down.joints.shoulder_deg * std::numbers::pi / 180.0);
  EXPECT_GT(up_elbow_height, 0.0);
  EXPECT_LT(down_elbow_height, 0.0);
}

TEST(PlanarArm, BoundariesOfTheReachAreAccepted) {
  const PlanarArm arm(free_params());
  const auto stretched = arm.inverse(arm.forward({0.0, 30.0, 0.0}));
  ASSERT_TRUE(stretched.has_value()) << stretched.error().message;
  EXPECT_NEAR(stretched->elbow_up.joints.shoulder_deg, 30.0, 1e-6);
  EXPECT_NEAR(stretched->elbow_up.joints.elbow_deg, 0.0, 1e-6);
  EXPECT_NEAR(stretched->elbow_down.joints.elbow_deg, 0.0, 1e-6);
  const auto folded = arm.inverse(arm.forward({0.0, 30.0, 180.0}));
  ASSERT_TRUE(folded.has_value()) << folded.error().message;
  EXPECT_NEAR(std::abs(folded->elbow_down.joints.elbow_deg), 180.0, 1e-6);
}

TEST(PlanarArm, RefusesTargetsOutOfReach) {
  const PlanarArm arm(free_params());
  const auto far = arm.inverse({0.2601, 0.0});
  ASSERT_FALSE(far.has_value());
  EXPECT_EQ(far.error().code, CellErrorCode::kBeyondReach);
  EXPECT_NE(far.error().message.find("0.26"), std::string::npos) << far.error().message;
  const auto near = arm.inverse({0.0199, 0.0});
  ASSERT_FALSE(near.has_value());
  EXPECT_EQ(near.error().code, CellErrorCode::kInsideReach);
  const auto nan = arm.inverse({kNaN, 0.0});
  ASSERT_FALSE(nan.has_value());
  EXPECT_EQ(nan.error().code, CellErrorCode::kNonFinite);
  const auto nan_base = arm.inverse({0.15, 0.0}, std::numeric_limits<double>::infinity());
  ASSERT_FALSE(nan_base.has_value());
  EXPECT_EQ(nan_base.error().code, CellErrorCode::kNonFinite);
  // A shoulder above the belt makes a belt point within the horizontal reach too far.
  const PlanarArm high(free_params(0.2));
  const auto below = high.inverse({0.2, 0.0});
  ASSERT_FALSE(below.has_value());
  EXPECT_EQ(below.error().code, CellErrorCode::kBeyondReach);
}

TEST(PlanarArm, LimitsAreCheckedPerSolution) {
  const PlanarArm arm;  // shoulder 0..180 by default
  const auto solutions = arm.inverse({0.158, 0.0});
  ASSERT_TRUE(solutions.has_value());
  EXPECT_TRUE(solutions->elbow_up.within_limits());
  ASSERT_FALSE(solutions->elbow_down.within_limits());
  EXPECT_EQ(*solutions->elbow_down.outside_limit, Joint::kShoulder);
  const auto fastest = arm.fastest_solution(*solutions, JointAngles{});
  ASSERT_TRUE(fastest.has_value());
  EXPECT_EQ(fastest->elbow, Elbow::kUp);

  ArmParams tight;
  tight.elbow_range = {-90.0, 90.0};
  const PlanarArm stiff(tight);
  const auto stiff_solutions = stiff.inverse({0.158, 0.0});
  ASSERT_TRUE(stiff_solutions.has_value());
  EXPECT_EQ(*stiff_solutions->elbow_up.outside_limit, Joint::kElbow);
  const auto none = stiff.fastest_solution(*stiff_solutions, JointAngles{});
  ASSERT_FALSE(none.has_value());
  EXPECT_EQ(none.error().code, CellErrorCode::kJointLimits);
  EXPECT_NE(none.error().message.find("elbow up needs elbow"), std::string::npos)
      << none.error().message;
  EXPECT_NE(none.error().message.find("elbow down needs shoulder"), std::string::npos)
      << none.error().message;
}

TEST(PlanarArm, BaseAngleTakesTheTurnThatFitsItsRange) {
  ArmParams params = free_params();
  params.base_range = {0.0, 360.0};
  const PlanarArm arm(params);
  const auto solutions = arm.inverse({0.2, 0.0}, -90.0);
  ASSERT_TRUE(solutions.has_value());
  EXPECT_DOUBLE_EQ(solutions->elbow_up.joints.base_deg, 270.0);
  EXPECT_TRUE(solutions->elbow_up.within_limits());

  ArmParams servo = free_params();
  servo.base_range = {-90.0, 90.0};
  const PlanarArm half(servo);
  const auto behind = half.inverse({0.2, 0.0}, 135.0);
  ASSERT_TRUE(behind.has_value());
  EXPECT_EQ(*behind->elbow_up.outside_limit, Joint::kBase);
  EXPECT_EQ(*behind->elbow_down.outside_limit, Joint::kBase);
}

TEST(PlanarArm, TravelTimeIsTheSlowestJoint) {
  ArmParams params = free_params();
  params.base_speed_deg_s = 90.0;
  params.shoulder_speed_deg_s = 30.0;
  params.elbow_speed_deg_s = 60.0;
  const PlanarArm arm(params);
  const JointAngles from{0.0, 10.0, -20.0};
  EXPECT_DOUBLE_EQ(arm.travel_time_s(from, {90.0, 10.0, -20.0}), 1.0);
  EXPECT_DOUBLE_EQ(arm.travel_time_s(from, {45.0, 40.0, -20.0}), 1.0);
  EXPECT_DOUBLE_EQ(arm.travel_time_s(from, {45.0, 25.0, -170.0}), 2.5);
  EXPECT_DOUBLE_EQ(arm.travel_time_s(from, from), 0.0);
  // Widest range over its speed: base 360 / 90, shoulder 360 / 30, elbow 360 / 60.
  EXPECT_DOUBLE_EQ(arm.max_travel_time_s(), 12.0);
}

TEST(PlanarArm, FastestSolutionIsTheOneReachedSoonest) {
  const PlanarArm arm(free_params());
  const auto solutions = arm.inverse({0.158, 0.0});
  ASSERT_TRUE(solutions.has_value());
  const auto from_down = arm.fastest_solution(*solutions, solutions->elbow_down.joints);
  ASSERT_TRUE(from_down.has_value());
  EXPECT_EQ(from_down->elbow, Elbow::kDown);
  const auto from_up = arm.fastest_solution(*solutions, {0.0, 80.0, -90.0});
  ASSERT_TRUE(from_up.has_value());
  EXPECT_EQ(from_up->elbow, Elbow::kUp);
}

TEST(PlanarArm, RefusesUnusableParameters) {
  auto with = [](auto change) {
    ArmParams params;
    change(params);
    return params;
  };
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) { p.link1_m = 0.0; })), std::invalid_argument);
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) { p.link2_m = -0.1; })), std::invalid_argument);
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) { p.link2_m = kNaN; })), std::invalid_argument);
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) { p.shoulder_height_m = -0.01; })),
               std::invalid_argument);
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) { p.elbow_speed_deg_s = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) {
                 p.base_range = {10.0, -10.0};
               })),
               std::invalid_argument);
  EXPECT_THROW(PlanarArm(with([](ArmParams& p) {
                 p.shoulder_range = {0.0, kNaN};
               })),
               std::invalid_argument);
  try {
    PlanarArm bad(with([](ArmParams& p) { p.shoulder_speed_deg_s = -5.0; }));
    FAIL() << "a negative speed was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("shoulder_speed_deg_s"), std::string::npos);
  }
}

TEST(PickTarget, JointsReachThePickPointOnTheBelt) {
  const CellLayout layout(PixelScale(paper::kPxPerMm640), paper::kBaseA640, paper::kHomeC640,
                          WorkVolume(0.0, 470.0, 0.0, 352.0));
  const PlanarArm arm;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(100.0, 620.0);
  std::uniform_real_distribution<double> v(20.0, 320.0);
  int reached = 0;
  for (int i = 0; i < 500; ++i) {
    const PlanePoint pick = layout.scale().to_plane({u(rng), v(rng)});
    const auto target = pick_target(layout, arm, pick);
    if (!target) {
      EXPECT_TRUE(target.error().code == CellErrorCode::kBeyondReach ||
                  target.error().code == CellErrorCode::kInsideReach)
          << target.error().message;
      continue;
    }
    ++reached;
    EXPECT_NEAR(target->radial_mm, distance_mm(layout.base_a(), pick), 1e-9);
    for (const ArmSolution* s : {&target->solutions.elbow_up, &target->solutions.elbow_down}) {
      EXPECT_NEAR(s->joints.base_deg, target->base_angle.signed_deg, 1e-9);
      const PlanePoint back = reached_point(layout, arm, s->joints);
      EXPECT_NEAR(back.x_mm, pick.x_mm, 1e-9);
      EXPECT_NEAR(back.y_mm, pick.y_mm, 1e-9);
      EXPECT_NEAR(arm.forward(s->joints).height_m, 0.0, 1e-12);
    }
  }
  EXPECT_GT(reached, 100);
}

TEST(PickTarget, RefusesThePointUnderTheBase) {
  const CellLayout layout(PixelScale(1.36), paper::kBaseA640, paper::kHomeC640,
                          WorkVolume(0.0, 470.0, 0.0, 352.0));
  const auto target = pick_target(layout, PlanarArm(), layout.base_a());
  ASSERT_FALSE(target.has_value());
  EXPECT_EQ(target.error().code, CellErrorCode::kZeroLength);
}

TEST(CellLayout, RefusesCoincidentOrNonFiniteFixedPoints) {
  const WorkVolume volume(0.0, 470.0, 0.0, 352.0);
  EXPECT_THROW(CellLayout(PixelScale(1.36), {356.0, 336.0}, {356.0, 336.0}, volume),
               std::invalid_argument);
  EXPECT_THROW(CellLayout(PixelScale(1.36), {kNaN, 336.0}, {600.0, 336.0}, volume),
               std::invalid_argument);
}

}  // namespace
}  // namespace relay::cell

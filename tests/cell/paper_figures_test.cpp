// The conveyor-cell paper's Tables 1-4 recomputed with relay::cell: what reproduces, what does
// not, and what the figures that do not reproduce imply. The paper prints every figure to two
// decimals; where it matters the tests check whether it truncated or rounded.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "relay/cell/base_angle.hpp"
#include "relay/cell/belt_velocity.hpp"
#include "relay/cell/interception.hpp"
#include "relay/cell/paper_cell.hpp"
#include "relay/cell/pick_target.hpp"
#include "relay/cell/pixel_scale.hpp"
#include "relay/cell/planar_arm.hpp"

namespace relay::cell {
namespace {

// Table 3, the object's centre in pixels.
constexpr ImagePoint kP1_640{89.5, 119.2};
constexpr ImagePoint kP2_640{225.0, 120.0};
constexpr ImagePoint kP3_640{360.2, 121.01};
constexpr ImagePoint kP4_640{368.05, 121.01};
constexpr ImagePoint kP1_320{90.03, 62.6};
constexpr ImagePoint kP2_320{125.1, 63.0};
constexpr ImagePoint kP3_320{160.17, 62.03};
constexpr ImagePoint kP4_320{165.32, 62.03};
// Table 6, the GMM's computational time per frame.
constexpr double kGmmTime640_s = 5.8629;
constexpr double kGmmTime320_s = 3.0423;

double truncated_2dp(double value) {
  return std::floor(value * 100.0 + 1e-9) / 100.0;
}
double rounded_2dp(double value) {
  return std::round(value * 100.0) / 100.0;
}

double angle_deg(ImagePoint a, ImagePoint c, ImagePoint p) {
  const auto angle = base_angle(a, c, p);
  EXPECT_TRUE(angle.has_value());
  return angle ? angle->signed_deg : 0.0;
}

ImagePoint halved(ImagePoint p) {
  return {p.u_px / 2.0, p.v_px / 2.0};
}

TEST(PaperTable1And3, BaseAngleAt640x480) {
  const auto angle = base_angle(paper::kBaseA640, paper::kHomeC640, kP4_640);
  ASSERT_TRUE(angle.has_value());
  EXPECT_NEAR(angle->signed_deg, 86.79, 0.01);  // 86.7920: the paper's 86.79 either way
  EXPECT_GT(angle->signed_deg, 0.0);            // P4 is up the image: counter-clockwise
  EXPECT_NEAR(truncated_2dp(angle->magnitude_deg), 86.79, 1e-9);
  EXPECT_NEAR(rounded_2dp(angle->magnitude_deg), 86.79, 1e-9);
}

// Table 2: AB = A to P4, AC, AD. In pixels every figure is our distance truncated (not rounded)
// to two decimals. In millimetres AB and AC are ours truncated, but AD is not: ours is 209.594
// (209.59 truncated or rounded), the paper's 209.58 is its own truncated 285.04 px divided by
// 1.36 (209.588) and truncated again.
TEST(PaperTable2, DistancesInPixelsAndMillimetres) {
  const PixelScale scale(paper::kPxPerMm640);
  const double ab_px = distance_px(paper::kBaseA640, kP4_640);
  const double ac_px = distance_px(paper::kBaseA640, paper::kHomeC640);
  const double ad_px = distance_px(paper::kBaseA640, paper::kBinD640);
  EXPECT_NEAR(ab_px, 215.3274, 1e-4);
  EXPECT_NEAR(truncated_2dp(ab_px), 215.32, 1e-9);
  EXPECT_NEAR(rounded_2dp(ab_px), 215.33, 1e-9);  // rounding would have printed 215.33
  EXPECT_DOUBLE_EQ(ac_px, 244.0);
  EXPECT_NEAR(ad_px, 285.0474, 1e-4);
  EXPECT_NEAR(truncated_2dp(ad_px), 285.04, 1e-9);
  EXPECT_NEAR(rounded_2dp(ad_px), 285.05, 1e-9);

  EXPECT_NEAR(truncated_2dp(scale.to_mm(ab_px)), 158.32, 1e-9);  // 158.329
  EXPECT_NEAR(truncated_2dp(scale.to_mm(ac_px)), 179.41, 1e-9);  // 179.412
  const double ad_mm = scale.to_mm(ad_px);
  EXPECT_NEAR(ad_mm, 209.594, 1e-3);
  EXPECT_NEAR(truncated_2dp(ad_mm), 209.59, 1e-9);  // the paper has 209.58
  EXPECT_NEAR(rounded_2dp(ad_mm), 209.59, 1e-9);
  EXPECT_NEAR(truncated_2dp(scale.to_mm(285.04)), 209.58, 1e-9);  // what the paper did
}

// The 320x240 column's 99.56 degrees. The paper gives A and C only at 640x480, and its 320x240
// run is a different run (P1..P3 are not the 640 positions halved). Findings:
//  - A and C halved, P4 = (165.32, 62.03): 96.82 degrees, not 99.56.
//  - A and C halved with P3 = (160.17, 62.03) instead: 99.551, which prints 99.55 truncated or
//    rounded; one hundredth short of the paper. The nearest reading, but not a reproduction.
//  - With C straight along +u from A (as at 640) and A on the halved row v = 168, P4 gives
//    99.56 only for A at u = 183.17 px, 5.17 px (7.6 mm) right of the halved base: not a plausible
//    remeasurement of a base that did not move.
TEST(Paper320x240, WhatTheComputedAngleOf99_56AllowsAndDoesNotAllow) {
  const PixelScale scale640(paper::kPxPerMm640);
  const PixelScale scale320 = scale640.at_width(paper::kCalibrationWidthPx, 320.0);
  EXPECT_NEAR(scale320.px_per_mm(), 0.68, 1e-12);
  const ImagePoint a = halved(paper::kBaseA640);
  const ImagePoint c = halved(paper::kHomeC640);

  const double with_p4 = angle_deg(a, c, kP4_320);
  EXPECT_NEAR(with_p4, 96.823, 1e-3);
  EXPECT_GT(std::abs(with_p4 - 99.56), 2.7);

  const double with_p3 = angle_deg(a, c, kP3_320);
  EXPECT_NEAR(with_p3, 99.551, 1e-3);
  EXPECT_NEAR(truncated_2dp(with_p3), 99.55, 1e-9);
  EXPECT_NEAR(rounded_2dp(with_p3), 99.55, 1e-9);

  // The base position on v = 168 that makes P4 read 99.56 (home along +u).
  const double target_rad = 99.565 * std::numbers::pi / 180.0;  // middle of [99.56, 99.57)
  const double base_u = kP4_320.u_px - (a.v_px - kP4_320.v_px) / std::tan(target_rad);
  const ImagePoint fitted_base{base_u, a.v_px};
  const double fitted = angle_deg(fitted_base, {base_u + 122.0, a.v_px}, kP4_320);
  EXPECT_NEAR(truncated_2dp(fitted), 99.56, 1e-9);
  EXPECT_NEAR(base_u, 183.17, 0.01);
  EXPECT_NEAR(scale320.to_mm(base_u - a.u_px), 7.6, 0.05);
}

// 16.99 mm/s (640) and 16.95 mm/s (320). The paper gives positions P1..P3 but no times.
//  - At 640 the steps P1->P2 and P2->P3 are 99.634 and 99.415 mm. A speed that prints 16.99
//    needs 5.8608..5.8643 s for the first step and 5.8479..5.8513 s for the second: no single
//    frame interval gives 16.99 for both, so the figure is one step's, a two-point difference.
//  - Table 6's GMM time per 640x480 frame, 5.8629 s, falls inside the first step's window, and
//    at 320x240 its 3.0423 s falls inside the window of P1->P2 (51.577 mm) for 16.95: both
//    columns read as "P1->P2 distance / per-frame computational time". That is our inference; the
//    paper does not say so.
TEST(PaperTable3, WhatTheBeltSpeedsImplyAboutTheFrameInterval) {
  const PixelScale scale640(paper::kPxPerMm640);
  const PixelScale scale320 = scale640.at_width(paper::kCalibrationWidthPx, 320.0);
  const double step1_mm = scale640.to_mm(distance_px(kP1_640, kP2_640));
  const double step2_mm = scale640.to_mm(distance_px(kP2_640, kP3_640));
  EXPECT_NEAR(step1_mm, 99.634, 1e-3);
  EXPECT_NEAR(step2_mm, 99.415, 1e-3);
  // Interval windows for a speed in [16.99, 17.00): (d / 17.00, d / 16.99].
  const double step1_min_s = step1_mm / 17.00;
  const double step1_max_s = step1_mm / 16.99;
  const double step2_min_s = step2_mm / 17.00;
  const double step2_max_s = step2_mm / 16.99;
  EXPECT_NEAR(step1_min_s, 5.8608, 1e-4);
  EXPECT_NEAR(step1_max_s, 5.8643, 1e-4);
  EXPECT_NEAR(step2_min_s, 5.8479, 1e-4);
  EXPECT_NEAR(step2_max_s, 5.8513, 1e-4);
  EXPECT_LT(step2_max_s, step1_min_s);  // disjoint
  EXPECT_GT(kGmmTime640_s, step1_min_s);
  EXPECT_LE(kGmmTime640_s, step1_max_s);
  EXPECT_FALSE(kGmmTime640_s <= step2_max_s);

  const double step1_320_mm = scale320.to_mm(distance_px(kP1_320, kP2_320));
  EXPECT_NEAR(step1_320_mm, 51.577, 1e-3);
  EXPECT_GT(kGmmTime320_s, step1_320_mm / 16.96);
  EXPECT_LE(kGmmTime320_s, step1_320_mm / 16.95);
}

// Not a reproduction of 16.99: with the assumption (ours) that P1, P2, P3 were one Table 6 frame
// time apart, the least-squares estimator uses all three positions and gives (P3 - P1) / 2T =
// 16.975 mm/s, between the two step speeds (16.994 and 16.957), with a residual showing that the
// steps were unequal.
TEST(PaperTable3, LeastSquaresOverP1ToP3UnderAnAssumedIntervalIsNotTheTwoPointFigure) {
  const PixelScale scale(paper::kPxPerMm640);
  const double assumed_interval_s = kGmmTime640_s;
  const std::vector<TrackSample> track{{0.0, scale.to_plane(kP1_640)},
                                       {assumed_interval_s, scale.to_plane(kP2_640)},
                                       {2.0 * assumed_interval_s, scale.to_plane(kP3_640)}};
  const auto fit = fit_belt_velocity(track);
  ASSERT_TRUE(fit.has_value()) << fit.error().message;
  EXPECT_NEAR(fit->motion.velocity.vx_mm_s,
              scale.to_mm(kP3_640.u_px - kP1_640.u_px) / (2.0 * assumed_interval_s), 1e-12);
  EXPECT_NEAR(fit->speed_mm_s, 16.975, 1e-3);
  const double step1_speed = scale.to_mm(distance_px(kP1_640, kP2_640)) / assumed_interval_s;
  const double step2_speed = scale.to_mm(distance_px(kP2_640, kP3_640)) / assumed_interval_s;
  EXPECT_NEAR(step1_speed, 16.994, 1e-3);
  EXPECT_NEAR(step2_speed, 16.957, 1e-3);
  EXPECT_GT(fit->speed_mm_s, step2_speed);
  EXPECT_LT(fit->speed_mm_s, step1_speed);
  EXPECT_GT(fit->rms_residual_mm, 0.05);
  EXPECT_EQ(fit->sample_count, 3u);
}

// P3 -> P4 is the interception shift: 7.85 px at 640 (5.15 px at 320). At the paper's own speed
// and scale that is 5.772 mm, i.e. an arm travel time of 0.340 s (0.447 s at 320x240). From home
// (base 0) to P4's 86.79 degrees in 0.340 s would take a base speed of at least 255 deg/s; from
// P3's direction (88.88 degrees, if the base had tracked the part) only 2.09 degrees.
TEST(PaperTable3, InterceptionShiftImpliesTheArmTravelTime) {
  const PixelScale scale640(paper::kPxPerMm640);
  const PixelScale scale320 = scale640.at_width(paper::kCalibrationWidthPx, 320.0);
  const double shift640_mm = scale640.to_mm(kP4_640.u_px - kP3_640.u_px);
  EXPECT_NEAR(kP4_640.u_px - kP3_640.u_px, 7.85, 1e-9);
  EXPECT_NEAR(shift640_mm, 5.772, 1e-3);
  const double travel640_s = shift640_mm / 16.99;
  EXPECT_NEAR(travel640_s, 0.3397, 1e-4);
  const double travel320_s = scale320.to_mm(kP4_320.u_px - kP3_320.u_px) / 16.95;
  EXPECT_NEAR(travel320_s, 0.4468, 1e-4);

  const double p3_deg = angle_deg(paper::kBaseA640, paper::kHomeC640, kP3_640);
  const double p4_deg = angle_deg(paper::kBaseA640, paper::kHomeC640, kP4_640);
  EXPECT_NEAR(p3_deg, 88.88, 0.01);
  EXPECT_NEAR(p3_deg - p4_deg, 2.09, 0.01);
  EXPECT_NEAR(p4_deg / travel640_s, 255.5, 0.5);
}

// The planner against the paper's P3 -> P4: the part at P3 moving at 16.99 mm/s, the arm at home
// (base 0) with the base the slowest joint at the speed the shift implies (86.79 deg / 0.3397 s).
// The fixed point the planner finds is the paper's P4, which says the paper's figures are
// consistent with a base-limited move from home that starts when the part is at P3.
TEST(PaperTable3, PlannerMeetsThePartAtP4WhenTheBaseTurnsAtTheImpliedSpeed) {
  const PixelScale scale(paper::kPxPerMm640);
  const CellLayout layout(scale, paper::kBaseA640, paper::kHomeC640,
                          WorkVolume::from_pixels({150.0, 80.0}, {560.0, 160.0}, scale));
  const double travel_s = scale.to_mm(kP4_640.u_px - kP3_640.u_px) / 16.99;
  ArmParams params;
  params.base_speed_deg_s = angle_deg(paper::kBaseA640, paper::kHomeC640, kP4_640) / travel_s;
  params.shoulder_speed_deg_s = 2.0 * params.base_speed_deg_s;
  params.elbow_speed_deg_s = 2.0 * params.base_speed_deg_s;
  const PlanarArm arm(params);
  const PartMotion part{0.0, scale.to_plane(kP3_640), {16.99, 0.0}};
  const auto meet = plan_interception(part, JointAngles{0.0, 60.0, -60.0}, 0.0, layout, arm);
  ASSERT_TRUE(meet.has_value()) << meet.error().message;
  EXPECT_NEAR(meet->point_px.u_px, kP4_640.u_px, 0.01);
  EXPECT_NEAR(meet->point_px.v_px, kP4_640.v_px, 1e-9);
  EXPECT_NEAR(meet->time_s, travel_s, 2e-4);
  EXPECT_NEAR(meet->solution.joints.base_deg, 86.79, 0.01);
}

// Table 4: links 0.12 and 0.14 m, object distance 0.158 m (= AB, 158.33 mm), theta1 41.70,
// theta2 32.01 degrees. Planar 2R IK with the target on the shoulder's horizontal (the paper's
// height 0) gives an elbow of 105.60 degrees (interior angle 74.40) and a shoulder of 58.59 (elbow
// up; -58.59 elbow down). Neither value of the paper follows:
//  - elbow 32.01 needs a reach of 0.24998 m (about 0.25 m), where the shoulder is 17.27;
//  - shoulder 41.70 (elbow up, on-axis target) needs a reach of 0.2046 m, where the elbow is 76.5;
//    so no single reach gives both;
//  - elbow 32.01 at a horizontal 0.158 m needs the shoulder 0.1937 m above the belt, and then the
//    shoulder is -33.53 (elbow up), not 41.70;
//  - the pose (41.70, -32.01) itself reaches (0.2276, 0.1034) m, (41.70, +32.01) reaches
//    (0.1289, 0.2142) m: points 0.25 m from the shoulder, not the paper's 0.158 m on the belt.
TEST(PaperTable4, OurInverseKinematicsOnThePapersInputs) {
  ArmParams free;
  free.shoulder_range = {-180.0, 180.0};
  const PlanarArm arm(free);
  const auto table4 = arm.inverse({0.158, 0.0});
  ASSERT_TRUE(table4.has_value());
  EXPECT_NEAR(table4->elbow_up.joints.elbow_deg, -105.60, 0.005);
  EXPECT_NEAR(table4->elbow_up.joints.shoulder_deg, 58.59, 0.005);
  EXPECT_NEAR(table4->elbow_down.joints.elbow_deg, 105.60, 0.005);
  EXPECT_NEAR(table4->elbow_down.joints.shoulder_deg, -58.59, 0.005);
  EXPECT_NEAR(180.0 - std::abs(table4->elbow_up.joints.elbow_deg), 74.40, 0.005);
  for (const ArmSolution* s : {&table4->elbow_up, &table4->elbow_down}) {
    EXPECT_GT(std::abs(std::abs(s->joints.shoulder_deg) - 41.70), 10.0);
    EXPECT_GT(std::abs(std::abs(s->joints.elbow_deg) - 32.01), 40.0);
  }

  // The full chain on P4 (the paper rounds AB 158.33 mm to 0.158 m).
  const PixelScale scale(paper::kPxPerMm640);
  const CellLayout layout(scale, paper::kBaseA640, paper::kHomeC640,
                          WorkVolume(0.0, 470.0, 0.0, 352.0));
  const auto p4 = pick_target(layout, PlanarArm(), scale.to_plane(kP4_640));
  ASSERT_TRUE(p4.has_value()) << p4.error().message;
  EXPECT_NEAR(p4->radial_mm, 158.33, 0.005);
  EXPECT_NEAR(p4->solutions.elbow_up.joints.base_deg, 86.79, 0.005);
  EXPECT_NEAR(p4->solutions.elbow_up.joints.shoulder_deg, 58.48, 0.005);
  EXPECT_NEAR(p4->solutions.elbow_up.joints.elbow_deg, -105.42, 0.005);
  EXPECT_TRUE(p4->solutions.elbow_up.within_limits());
  EXPECT_FALSE(p4->solutions.elbow_down.within_limits());  // link 1 under the belt
}

TEST(PaperTable4, WhichConventionsCouldGiveThePapersAngles) {
  ArmParams free;
  free.shoulder_range = {-180.0, 180.0};
  const PlanarArm arm(free);

  // The reach at which the elbow is 32.01: the distance of the pose (0, 32.01).
  const ArmPlanePoint bent = arm.forward({0.0, 0.0, 32.01});
  const double reach_for_elbow_m = std::hypot(bent.radial_m, bent.height_m);
  EXPECT_NEAR(reach_for_elbow_m, 0.24998, 1e-5);
  const auto at_that_reach = arm.inverse({reach_for_elbow_m, 0.0});
  ASSERT_TRUE(at_that_reach.has_value());
  EXPECT_NEAR(at_that_reach->elbow_up.joints.elbow_deg, -32.01, 1e-9);
  EXPECT_NEAR(at_that_reach->elbow_up.joints.shoulder_deg, 17.27, 0.005);

  // The reach at which the elbow-up shoulder of an on-axis target is 41.70 (it falls with r).
  double near_m = 0.03;
  double far_m = 0.26;
  while (far_m - near_m > 1e-12) {
    const double mid_m = 0.5 * (near_m + far_m);
    const auto s = arm.inverse({mid_m, 0.0});
    ASSERT_TRUE(s.has_value());
    (s->elbow_up.joints.shoulder_deg > 41.70 ? near_m : far_m) = mid_m;
  }
  EXPECT_NEAR(near_m, 0.2046, 1e-4);
  const auto at_shoulder_reach = arm.inverse({near_m, 0.0});
  ASSERT_TRUE(at_shoulder_reach.has_value());
  EXPECT_NEAR(std::abs(at_shoulder_reach->elbow_up.joints.elbow_deg), 76.5, 0.05);
  EXPECT_GT(std::abs(near_m - reach_for_elbow_m), 0.04);  // no single reach gives both

  // A shoulder above the belt that makes 0.158 m horizontal a 0.24998 m reach.
  ArmParams raised = free;
  raised.shoulder_height_m = std::sqrt(reach_for_elbow_m * reach_for_elbow_m - 0.158 * 0.158);
  EXPECT_NEAR(raised.shoulder_height_m, 0.1937, 1e-4);
  const auto from_above = PlanarArm(raised).inverse({0.158, 0.0});
  ASSERT_TRUE(from_above.has_value());
  EXPECT_NEAR(from_above->elbow_up.joints.elbow_deg, -32.01, 1e-9);
  EXPECT_NEAR(from_above->elbow_up.joints.shoulder_deg, -33.53, 0.005);
  EXPECT_NEAR(from_above->elbow_down.joints.shoulder_deg, -68.07, 0.005);

  // Where the paper's pose would put the pick point.
  const ArmPlanePoint up_pose = arm.forward({0.0, 41.70, -32.01});
  EXPECT_NEAR(up_pose.radial_m, 0.2276, 1e-4);
  EXPECT_NEAR(up_pose.height_m, 0.1034, 1e-4);
  const ArmPlanePoint down_pose = arm.forward({0.0, 41.70, 32.01});
  EXPECT_NEAR(down_pose.radial_m, 0.1289, 1e-4);
  EXPECT_NEAR(down_pose.height_m, 0.2142, 1e-4);
}

}  // namespace
}  // namespace relay::cell

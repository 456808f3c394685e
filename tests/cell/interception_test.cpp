#include "relay/cell/interception.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "non_finite.hpp"
#include "relay/cell/paper_cell.hpp"
#include "relay/cell/pick_target.hpp"

namespace relay::cell {
namespace {

using test::kNaN;

// The paper's cell at 640x480 with a work volume over the belt: u 150..560 px, v 80..160 px
// (the paper gives no X_wmin..Y_wmax figures; these cover its Table 3 positions).
CellLayout paper_layout() {
  const PixelScale scale(paper::kPxPerMm640);
  return CellLayout(scale, paper::kBaseA640, paper::kHomeC640,
                    WorkVolume::from_pixels({150.0, 80.0}, {560.0, 160.0}, scale));
}

// Home pose: base along A->C, the arm raised clear of the belt.
const JointAngles kHome{0.0, 60.0, -60.0};

// Independent of the scan-and-bisect: whether the arm, starting at `current` at now_s, is at
// the part's position by time_s.
bool in_time(const PartMotion& part, const JointAngles& current, double now_s, double time_s,
             const CellLayout& layout, const PlanarArm& arm) {
  const PlanePoint p = part.position_at(time_s);
  if (!layout.work_volume().contains(p)) return false;
  const auto target = pick_target(layout, arm, p);
  if (!target) return false;
  const auto solution = arm.fastest_solution(target->solutions, current);
  if (!solution) return false;
  return arm.travel_time_s(current, solution->joints) <= time_s - now_s;
}

TEST(Interception, MeetsAMovingPartAtTheEarliestFeasibleTime) {
  const CellLayout layout = paper_layout();
  const PlanarArm arm;
  const PixelScale& scale = layout.scale();
  const PartMotion part{10.0, scale.to_plane({225.0, 120.0}), {16.99, 0.0}};
  const double now_s = 10.5;
  const InterceptionOptions options;
  const auto meet = plan_interception(part, kHome, now_s, layout, arm, options);
  ASSERT_TRUE(meet.has_value()) << meet.error().message;

  EXPECT_GE(meet->time_s, now_s);
  EXPECT_LE(meet->travel_time_s, meet->time_s - now_s);
  EXPECT_TRUE(meet->solution.within_limits());
  const PlanePoint predicted = part.position_at(meet->time_s);
  EXPECT_NEAR(meet->point.x_mm, predicted.x_mm, 1e-9);
  EXPECT_NEAR(meet->point.y_mm, predicted.y_mm, 1e-9);
  EXPECT_NEAR(meet->point_px.u_px, scale.to_px(predicted.x_mm), 1e-9);
  EXPECT_TRUE(layout.work_volume().contains(meet->point));
  const PlanePoint reached = reached_point(layout, arm, meet->solution.joints);
  EXPECT_NEAR(reached.x_mm, meet->point.x_mm, 1e-9);
  EXPECT_NEAR(reached.y_mm, meet->point.y_mm, 1e-9);
  EXPECT_NEAR(meet->travel_time_s, arm.travel_time_s(kHome, meet->solution.joints), 1e-12);

  // Earliest: a fine brute-force scan finds nothing feasible before it, beyond the tolerance.
  const double first_s = [&] {
    for (double t = now_s; t < now_s + 60.0; t += 1e-5) {
      if (in_time(part, kHome, now_s, t, layout, arm)) return t;
    }
    return kNaN;
  }();
  ASSERT_FALSE(std::isnan(first_s));
  EXPECT_NEAR(meet->time_s, first_s, options.tolerance_s + 1e-5);
  EXPECT_FALSE(in_time(part, kHome, now_s, meet->time_s - 2.0 * options.tolerance_s, layout, arm));
}

TEST(Interception, APartAtRestIsMetAfterTheTravelTime) {
  const CellLayout layout = paper_layout();
  const PlanarArm arm;
  const PlanePoint rest = layout.scale().to_plane({400.0, 121.0});
  const PartMotion part{0.0, rest, {0.0, 0.0}};
  const double now_s = 3.0;
  const auto meet = plan_interception(part, kHome, now_s, layout, arm);
  ASSERT_TRUE(meet.has_value()) << meet.error().message;
  const auto target = pick_target(layout, arm, rest);
  ASSERT_TRUE(target.has_value());
  const auto solution = arm.fastest_solution(target->solutions, kHome);
  ASSERT_TRUE(solution.has_value());
  const double travel_s = arm.travel_time_s(kHome, solution->joints);
  EXPECT_GT(travel_s, 0.5);
  EXPECT_GE(meet->time_s, now_s + travel_s);
  EXPECT_LE(meet->time_s, now_s + travel_s + InterceptionOptions{}.tolerance_s);
}

TEST(Interception, AnArmAlreadyThereMeetsThePartNow) {
  const CellLayout layout = paper_layout();
  const PlanarArm arm;
  const PartMotion part{0.0, layout.scale().to_plane({300.0, 121.0}), {16.99, 0.0}};
  const double now_s = 2.0;
  const auto target = pick_target(layout, arm, part.position_at(now_s));
  ASSERT_TRUE(target.has_value());
  const JointAngles there = target->solutions.elbow_up.joints;
  const auto meet = plan_interception(part, there, now_s, layout, arm);
  ASSERT_TRUE(meet.has_value()) << meet.error().message;
  EXPECT_DOUBLE_EQ(meet->time_s, now_s);
  EXPECT_DOUBLE_EQ(meet->travel_time_s, 0.0);
}

TEST(Interception, WaitsForAPartThatHasNotEnteredYet) {
  const CellLayout layout = paper_layout();
  const PlanarArm arm;
  const PixelScale& scale = layout.scale();
  const PartMotion part{0.0, scale.to_plane({50.0, 120.0}), {16.99, 0.0}};
  const double entry_s = (layout.work_volume().x_min_mm() - part.position.x_mm) / 16.99;
  // An arm already waiting over the entry meets the part as soon as it is inside.
  const auto target = pick_target(layout, arm, part.position_at(entry_s + 0.5));
  ASSERT_TRUE(target.has_value());
  const auto meet = plan_interception(part, target->solutions.elbow_up.joints, 0.0, layout, arm);
  ASSERT_TRUE(meet.has_value()) << meet.error().message;
  EXPECT_GT(meet->time_s, entry_s);
  EXPECT_LT(meet->time_s, entry_s + 0.5 + 1e-3);
  EXPECT_TRUE(layout.work_volume().contains(meet->point));
}

TEST(Interception, RefusesAPartThatHasLeft) {
  const CellLayout layout = paper_layout();
  const PartMotion part{0.0, layout.scale().to_plane({600.0, 120.0}), {16.99, 0.0}};
  const auto meet = plan_interception(part, kHome, 1.0, layout, PlanarArm());
  ASSERT_FALSE(meet.has_value());
  EXPECT_EQ(meet.error().code, CellErrorCode::kLeavesWorkVolume);
  EXPECT_NE(meet.error().message.find("left"), std::string::npos) << meet.error().message;
}

TEST(Interception, RefusesAPathThatMissesTheWorkVolume) {
  const CellLayout layout = paper_layout();
  const PartMotion part{0.0, layout.scale().to_plane({100.0, 200.0}), {16.99, 0.0}};
  const auto meet = plan_interception(part, kHome, 0.0, layout, PlanarArm());
  ASSERT_FALSE(meet.has_value());
  EXPECT_EQ(meet.error().code, CellErrorCode::kOutsideWorkVolume);
}

TEST(Interception, RefusesWhenTheArmIsTooSlowForThePart) {
  const CellLayout layout = paper_layout();
  ArmParams slow;
  slow.base_speed_deg_s = 1.0;
  slow.shoulder_speed_deg_s = 1.0;
  slow.elbow_speed_deg_s = 1.0;
  const PlanarArm arm(slow);
  // Near the far end of the work volume, moving out of it fast.
  const PartMotion part{0.0, layout.scale().to_plane({500.0, 120.0}), {50.0, 0.0}};
  const auto meet = plan_interception(part, kHome, 0.0, layout, arm);
  ASSERT_FALSE(meet.has_value());
  EXPECT_EQ(meet.error().code, CellErrorCode::kLeavesWorkVolume);
  EXPECT_NE(meet.error().message.find("before the arm"), std::string::npos) << meet.error().message;
}

TEST(Interception, RefusesAWorkVolumeOutOfReach) {
  const PixelScale scale(paper::kPxPerMm640);
  // Top-left corner of the image, more than 260 mm from the base at every point.
  const CellLayout far(scale, paper::kBaseA640, paper::kHomeC640,
                       WorkVolume::from_pixels({0.0, 0.0}, {100.0, 40.0}, scale));
  const PartMotion part{0.0, scale.to_plane({10.0, 20.0}), {16.99, 0.0}};
  const auto meet = plan_interception(part, kHome, 0.0, far, PlanarArm());
  ASSERT_FALSE(meet.has_value());
  EXPECT_EQ(meet.error().code, CellErrorCode::kNoReachableSolution);
  EXPECT_NE(meet.error().message.find("links reach"), std::string::npos) << meet.error().message;
}

TEST(Interception, RefusesJointLimitsEverywhere) {
  const CellLayout layout = paper_layout();
  ArmParams params;
  params.base_range = {-30.0, 30.0};  // the belt is 60..140 degrees from home
  const PlanarArm arm(params);
  const PartMotion part{0.0, layout.scale().to_plane({200.0, 120.0}), {16.99, 0.0}};
  const auto meet = plan_interception(part, kHome, 0.0, layout, arm);
  ASSERT_FALSE(meet.has_value());
  EXPECT_EQ(meet.error().code, CellErrorCode::kNoReachableSolution);
  EXPECT_NE(meet.error().message.find("base"), std::string::npos) << meet.error().message;
}

TEST(Interception, RefusesBadInput) {
  const CellLayout layout = paper_layout();
  const PlanarArm arm;
  const PartMotion part{0.0, layout.scale().to_plane({300.0, 120.0}), {16.99, 0.0}};
  auto code = [&](const PartMotion& p, const JointAngles& j, double now_s,
                  const InterceptionOptions& o) {
    const auto meet = plan_interception(p, j, now_s, layout, arm, o);
    EXPECT_FALSE(meet.has_value());
    return meet ? CellErrorCode::kNonFinite : meet.error().code;
  };
  EXPECT_EQ(code(part, kHome, kNaN, {}), CellErrorCode::kNonFinite);
  EXPECT_EQ(code(PartMotion{0.0, {kNaN, 0.0}, {}}, kHome, 0.0, {}), CellErrorCode::kNonFinite);
  EXPECT_EQ(code(part, JointAngles{0.0, kNaN, 0.0}, 0.0, {}), CellErrorCode::kNonFinite);
  EXPECT_EQ(code(part, kHome, 0.0, InterceptionOptions{0.0, 1e-4, 60.0}),
            CellErrorCode::kNotPositive);
  EXPECT_EQ(code(part, kHome, 0.0, InterceptionOptions{0.01, -1.0, 60.0}),
            CellErrorCode::kNotPositive);
  EXPECT_EQ(code(part, kHome, 0.0, InterceptionOptions{0.01, 1e-4, kNaN}),
            CellErrorCode::kNotPositive);
}

}  // namespace
}  // namespace relay::cell

#include "relay/sim_conveyor/belt_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

namespace relay::sim_conveyor {
namespace {

void expect_same_parts(const BeltWorld& a, const BeltWorld& b, double tolerance_mm) {
  ASSERT_EQ(a.parts().size(), b.parts().size());
  for (std::size_t i = 0; i < a.parts().size(); ++i) {
    const Part& p = a.parts()[i];
    const Part& q = b.parts()[i];
    EXPECT_EQ(p.id, q.id);
    EXPECT_NEAR(p.x_mm, q.x_mm, tolerance_mm);
    EXPECT_NEAR(p.y_mm, q.y_mm, tolerance_mm);
    EXPECT_NEAR(p.orientation_deg, q.orientation_deg, 1e-9);
    EXPECT_EQ(p.colour_index, q.colour_index);
    EXPECT_EQ(p.on_belt, q.on_belt);
  }
}

// Steps until a part is wholly in the paper's view (x 20..450 mm), or fails after an hour.
BeltWorld world_with_a_part_in_view(const ConveyorScenario& s = {}) {
  BeltWorld world(s);
  while (world.time_s() < 3600.0) {
    world.step(0.1);
    for (const Part& p : world.parts()) {
      if (p.x_mm > 100.0 && p.x_mm < 400.0) return world;
    }
  }
  ADD_FAILURE() << "no part came into view in an hour";
  return world;
}

TEST(BeltWorld, TheSameSeedGivesTheSameCell) {
  BeltWorld a{ConveyorScenario{}};
  BeltWorld b{ConveyorScenario{}};
  ConveyorScenario other;
  other.seed = 2;
  BeltWorld c(other);
  bool differs = false;
  for (int i = 0; i < 3000; ++i) {
    a.step(0.05);
    b.step(0.05);
    c.step(0.05);
    ASSERT_EQ(a.belt_speed_mm_s(), b.belt_speed_mm_s());
    ASSERT_EQ(a.belt_travel_mm(), b.belt_travel_mm());
    expect_same_parts(a, b, 0.0);
    differs = differs || a.belt_speed_mm_s() != c.belt_speed_mm_s();
  }
  EXPECT_GT(a.arrived_count(), 5u);
  EXPECT_TRUE(differs) << "seed 2 gave the belt of seed 1";
}

TEST(BeltWorld, TheBeltDoesNotDependOnHowTimeIsCutIntoSteps) {
  BeltWorld camera_rate{ConveyorScenario{}};
  BeltWorld arm_rate{ConveyorScenario{}};
  for (int i = 0; i < 30 * 120; ++i) camera_rate.step(1.0 / 30.0);
  for (int i = 0; i < 100 * 120; ++i) arm_rate.step(0.01);
  EXPECT_NEAR(camera_rate.time_s(), arm_rate.time_s(), 1e-9);
  EXPECT_NEAR(camera_rate.belt_travel_mm(), arm_rate.belt_travel_mm(), 1e-6);
  EXPECT_EQ(camera_rate.belt_speed_mm_s(), arm_rate.belt_speed_mm_s());
  expect_same_parts(camera_rate, arm_rate, 1e-6);
}

TEST(BeltWorld, SpeedJitterIsBoundedAndAveragesToTheConfiguredSpeed) {
  const ConveyorScenario s;
  BeltWorld world(s);
  const double v = s.belt.speed_mm_s;
  const double limit = s.belt.jitter.limit_fraction;
  double sum = 0.0;
  double sum_sq = 0.0;
  double lowest = v;
  double highest = v;
  const int steps = 20 * 1800;  // 30 minutes, 50 ms steps
  for (int i = 0; i < steps; ++i) {
    world.step(0.05);
    const double speed = world.belt_speed_mm_s();
    ASSERT_GE(speed, v * (1.0 - limit) - 1e-9);
    ASSERT_LE(speed, v * (1.0 + limit) + 1e-9);
    sum += speed;
    sum_sq += speed * speed;
    lowest = std::min(lowest, speed);
    highest = std::max(highest, speed);
  }
  const double mean = sum / steps;
  const double stddev = std::sqrt(sum_sq / steps - mean * mean);
  // The walk's time constant is 4 s: 1800 s hold some 225 independent stretches, so the mean is
  // within 0.2 % of nominal (1.5 standard errors) and the spread near the configured 2 %.
  EXPECT_NEAR(mean, v, 0.005 * v);
  EXPECT_NEAR(stddev / v, s.belt.jitter.stddev_fraction, 0.5 * s.belt.jitter.stddev_fraction);
  EXPECT_NEAR(world.belt_travel_mm() / world.time_s(), v, 0.005 * v);
  EXPECT_GT(highest - lowest, 0.04 * v) << "the speed hardly varies";
}

TEST(BeltWorld, WithoutJitterTheBeltRunsAtItsSpeed) {
  ConveyorScenario s;
  s.belt.jitter.stddev_fraction = 0.0;
  BeltWorld world(s);
  for (int i = 0; i < 1000; ++i) {
    world.step(0.037);
    ASSERT_DOUBLE_EQ(world.belt_speed_mm_s(), 16.99);
  }
  EXPECT_NEAR(world.belt_travel_mm(), 16.99 * 37.0, 1e-6);
}

TEST(BeltWorld, PartsArriveWithTheConfiguredMeanAndNeverOverlap) {
  const ConveyorScenario s;
  BeltWorld world(s);
  const double min_spacing_mm = s.parts.size_mm * std::sqrt(2.0) + s.parts.min_gap_mm;
  std::vector<double> arrivals_s;
  std::map<int, int> colour_counts;
  while (world.time_s() < 6000.0) {
    const StepEvents events = world.step(0.1);
    for (int id : events.arrived) {
      const auto part = world.find_part(id);
      ASSERT_TRUE(part.has_value());
      // Put on at the upstream end: at most one step's travel past it.
      EXPECT_GE(part->x_mm, s.belt.start_x_mm);
      EXPECT_LE(part->x_mm, s.belt.start_x_mm + 0.1 * 16.99 * 1.06);
      EXPECT_GT(part->entered_at_s, world.time_s() - 0.1 - 1e-9);
      EXPECT_LE(part->entered_at_s, world.time_s() + 1e-9);
      arrivals_s.push_back(part->entered_at_s);
      ++colour_counts[static_cast<int>(part->colour_index)];
    }
    for (int id : events.departed) EXPECT_FALSE(world.find_part(id).has_value());
    const auto& parts = world.parts();
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Part& p = parts[i];
      ASSERT_LE(p.x_mm, s.belt.end_x_mm);
      EXPECT_GE(p.y_mm, s.belt.y_min_mm + s.parts.size_mm / 2.0 - 1e-9);
      EXPECT_LE(p.y_mm, s.belt.y_max_mm - s.parts.size_mm / 2.0 + 1e-9);
      EXPECT_LE(std::abs(p.orientation_deg), s.parts.orientation_spread_deg);
      for (std::size_t j = i + 1; j < parts.size(); ++j) {
        // Circles round the footprints stay min_gap_mm apart: the squares cannot touch.
        ASSERT_GE(std::hypot(p.x_mm - parts[j].x_mm, p.y_mm - parts[j].y_mm), min_spacing_mm - 1e-6)
            << "parts " << p.id << " and " << parts[j].id << " at t " << world.time_s();
      }
    }
  }
  ASSERT_GT(arrivals_s.size(), 500u);
  const double mean_interval_s =
      (arrivals_s.back() - arrivals_s.front()) / static_cast<double>(arrivals_s.size() - 1);
  // ~750 intervals with a standard deviation of 5.2 s: the mean is within 0.2 s (1.1 s.e.) of 8.
  EXPECT_NEAR(mean_interval_s, s.parts.mean_interval_s, 0.5);
  double shortest_s = 1e9;
  for (std::size_t i = 1; i < arrivals_s.size(); ++i) {
    shortest_s = std::min(shortest_s, arrivals_s[i] - arrivals_s[i - 1]);
  }
  EXPECT_GE(shortest_s, min_spacing_mm / (16.99 * 1.05) - 1e-6);
  // Every colour turns up, near its share (a fifth) of the parts.
  ASSERT_EQ(colour_counts.size(), s.parts.colours.size());
  for (const auto& [colour, count] : colour_counts) {
    EXPECT_NEAR(static_cast<double>(count) / arrivals_s.size(), 0.2, 0.05) << colour;
  }
  EXPECT_EQ(world.arrived_count(), arrivals_s.size());
  EXPECT_EQ(world.arrived_count(), world.departed_count() + world.parts().size());
}

TEST(BeltWorld, PartsLeaveAtTheDownstreamEnd) {
  const ConveyorScenario s;
  BeltWorld world(s);
  std::map<int, double> last_x;
  int departures = 0;
  while (departures < 5 && world.time_s() < 3600.0) {
    const StepEvents events = world.step(0.1);
    for (int id : events.departed) {
      ++departures;
      ASSERT_TRUE(last_x.count(id));
      EXPECT_GT(last_x[id], s.belt.end_x_mm - 0.1 * 16.99 * 1.06);
    }
    for (const Part& p : world.parts()) last_x[p.id] = p.x_mm;
  }
  EXPECT_EQ(departures, 5);
}

TEST(BeltWorld, PickQueriesFindThePartWithinToleranceOnly) {
  BeltWorld world = world_with_a_part_in_view();
  const Part target = *std::find_if(world.parts().begin(), world.parts().end(),
                                    [](const Part& p) { return p.x_mm > 100.0; });
  const auto at = world.part_near(target.x_mm, target.y_mm, 0.5);
  ASSERT_TRUE(at.has_value());
  EXPECT_EQ(at->id, target.id);
  const auto near = world.part_near(target.x_mm + 3.0, target.y_mm - 4.0, 5.1);
  ASSERT_TRUE(near.has_value());
  EXPECT_EQ(near->id, target.id);
  EXPECT_FALSE(world.part_near(target.x_mm + 3.0, target.y_mm - 4.0, 4.9).has_value());
  // The belt moves on: where the part was is no longer where it is.
  world.step(1.0);
  EXPECT_FALSE(world.part_near(target.x_mm, target.y_mm, 10.0).has_value());
  const Part moved = *world.find_part(target.id);
  EXPECT_NEAR(moved.x_mm - target.x_mm, world.belt_speed_mm_s(), 0.06 * 16.99);
  EXPECT_EQ(world.part_near(moved.x_mm, moved.y_mm, 2.0)->id, target.id);
}

TEST(BeltWorld, ThePickQueryTakesTheNearestOfTwo) {
  BeltWorld world{ConveyorScenario{}};
  while (world.parts().size() < 2) world.step(0.1);
  const Part& a = world.parts()[0];
  const Part& b = world.parts()[1];
  const double mid_x = (a.x_mm + b.x_mm) / 2.0;
  const double mid_y = (a.y_mm + b.y_mm) / 2.0;
  const double big = std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
  const auto toward_a = world.part_near(mid_x + 0.1 * (a.x_mm - mid_x), mid_y, big);
  ASSERT_TRUE(toward_a.has_value());
  EXPECT_EQ(toward_a->id, a.id);
  const auto toward_b = world.part_near(mid_x + 0.1 * (b.x_mm - mid_x), mid_y, big);
  ASSERT_TRUE(toward_b.has_value());
  EXPECT_EQ(toward_b->id, b.id);
}

TEST(BeltWorld, RemovingAPartTakesItOutOfTheWorld) {
  BeltWorld world = world_with_a_part_in_view();
  const Part target = world.parts().back();
  const std::size_t before = world.parts().size();
  const auto removed = world.remove_part(target.id);
  ASSERT_TRUE(removed.has_value());
  EXPECT_EQ(removed->id, target.id);
  EXPECT_EQ(world.parts().size(), before - 1);
  EXPECT_FALSE(world.find_part(target.id).has_value());
  EXPECT_FALSE(world.part_near(target.x_mm, target.y_mm, 1.0).has_value());
  EXPECT_FALSE(world.remove_part(target.id).has_value());
  EXPECT_FALSE(world.remove_part(987654).has_value());
  EXPECT_EQ(world.removed_count(), 1u);
  // The others ride on as before.
  world.step(0.5);
  EXPECT_EQ(world.arrived_count(),
            world.removed_count() + world.departed_count() + world.parts().size());
}

TEST(BeltWorld, ALiftedPartStaysWhereTheGripperPutsIt) {
  BeltWorld world = world_with_a_part_in_view();
  const Part target = world.parts().back();
  EXPECT_FALSE(world.move_lifted_part(target.id, 1.0, 2.0, 3.0)) << "moved a part on the belt";
  ASSERT_TRUE(world.lift_part(target.id));
  EXPECT_FALSE(world.lift_part(987654));
  world.step(2.0);
  Part lifted = *world.find_part(target.id);
  EXPECT_FALSE(lifted.on_belt);
  EXPECT_DOUBLE_EQ(lifted.x_mm, target.x_mm);
  EXPECT_FALSE(world.part_near(target.x_mm, target.y_mm, 1.0).has_value());
  ASSERT_TRUE(world.move_lifted_part(target.id, 367.6, 66.2, 10.0));
  lifted = *world.find_part(target.id);
  EXPECT_DOUBLE_EQ(lifted.x_mm, 367.6);
  EXPECT_DOUBLE_EQ(lifted.y_mm, 66.2);
  EXPECT_DOUBLE_EQ(lifted.orientation_deg, 10.0);
  EXPECT_TRUE(world.remove_part(target.id).has_value());
}

TEST(BeltWorld, BadStepsAreRefused) {
  BeltWorld world{ConveyorScenario{}};
  EXPECT_THROW(world.step(-0.1), std::invalid_argument);
  EXPECT_THROW(world.step(std::nan("")), std::invalid_argument);
  EXPECT_THROW(world.step(std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_NO_THROW(world.step(0.0));
  EXPECT_EQ(world.time_s(), 0.0);
  ConveyorScenario bad;
  bad.belt.speed_mm_s = -1.0;
  EXPECT_THROW(BeltWorld{bad}, ScenarioError);
}

}  // namespace
}  // namespace relay::sim_conveyor

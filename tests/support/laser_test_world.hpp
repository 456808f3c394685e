#pragma once

// The world the laser client and simulator tests measure: one wall, so that the expected ranges
// can be worked out by hand.

#include "relay/sim_world/scenario.hpp"

namespace relay::test {

// A wall 1 m in front of the laser (laser at x = 0.3 m on the robot at the origin), 10 m long:
// straight ahead reads 1000 mm, straight right (parallel to the wall) returns nothing.
inline sim_world::Scenario wall_one_metre_ahead() {
  sim_world::Scenario scenario;
  scenario.walls.push_back(sim_world::Wall{{1.3, -5.0}, {1.3, 5.0}});
  return scenario;
}

}  // namespace relay::test

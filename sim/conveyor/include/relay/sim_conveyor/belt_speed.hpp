#pragma once

#include <cstdint>

#include "relay/sim_conveyor/conveyor_scenario.hpp"
#include "relay/sim_conveyor/rng.hpp"

namespace relay::sim_conveyor {

// The belt's true speed: the nominal speed times (1 + f), f a mean-reverting random walk with the
// spec's standard deviation and time constant, clipped to +-limit_fraction. f changes on a fixed
// 10 ms tick whatever the callers' steps, so the belt's travel at a given time does not depend on
// how the time was cut into steps (a camera at 30 Hz and an arm at 100 Hz see one belt).
class BeltSpeed {
 public:
  static constexpr double kTickS = 0.01;

  BeltSpeed(const BeltSpec& spec, std::uint64_t seed);

  // Moves time on by dt_s (>= 0) and returns the distance the belt travelled meanwhile, mm.
  double advance(double dt_s);
  double speed_mm_s() const { return nominal_mm_s_ * (1.0 + fraction_); }
  double nominal_mm_s() const { return nominal_mm_s_; }

 private:
  void tick();

  double nominal_mm_s_;
  BeltJitter jitter_;
  double keep_per_tick_;   // exp(-tick / time constant)
  double drive_per_tick_;  // stddev * sqrt(1 - keep^2): keeps the walk's stddev at the spec's
  Rng rng_;
  double fraction_ = 0.0;
  double into_tick_s_ = 0.0;
};

}  // namespace relay::sim_conveyor

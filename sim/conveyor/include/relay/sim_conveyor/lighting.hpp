#pragma once

#include <cstdint>
#include <vector>

#include "relay/sim_conveyor/conveyor_scenario.hpp"
#include "relay/sim_conveyor/rng.hpp"

namespace relay::sim_conveyor {

// The light on the cell at one instant: a pixel of reflectance R (0..255) reads
// R * gain * vignetting(u, v) + offset_grey before the sensor's noise.
struct LightState {
  double gain = 1.0;
  double offset_grey = 0.0;
  bool lamp_on = false;
};

// The light as a function of time alone, so a frame's light does not depend on which frames came
// before it: drift (sinusoids), the lamp's switching times (drawn from the seed, in order, as far
// as has been asked), and a flicker that is a hash of the seed and the time.
class Lighting {
 public:
  Lighting(const LightSpec& spec, std::uint64_t seed);

  LightState at(double time_s) const;
  // The lamp's switching times up to time_s, in order; the lamp starts off.
  std::vector<double> switch_times_until(double time_s) const;
  const LightSpec& spec() const { return spec_; }

 private:
  void extend_to(double time_s) const;

  LightSpec spec_;
  std::uint64_t seed_;
  double drift_phase_rad_;
  double offset_phase_rad_;
  // The schedule is drawn lazily; drawing it in order keeps it the same whatever is asked when.
  mutable std::vector<double> switches_s_;
  mutable Rng switch_rng_;
  mutable double drawn_until_s_ = 0.0;
};

}  // namespace relay::sim_conveyor

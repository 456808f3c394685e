#include "relay/sim_conveyor/lighting.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace relay::sim_conveyor {

namespace {

constexpr double kTwoPi = 6.283185307179586;

}  // namespace

Lighting::Lighting(const LightSpec& spec, std::uint64_t seed)
    : spec_(spec), seed_(seed), switch_rng_(stream_seed(seed, Stream::kLightSteps)) {
  // Phases from the seed, so two cells with different seeds do not brighten in step.
  drift_phase_rad_ = kTwoPi * switch_rng_.uniform();
  offset_phase_rad_ = kTwoPi * switch_rng_.uniform();
}

void Lighting::extend_to(double time_s) const {
  if (spec_.step_mean_interval_s <= 0.0) return;
  while (drawn_until_s_ <= time_s) {
    drawn_until_s_ += switch_rng_.exponential(spec_.step_mean_interval_s);
    switches_s_.push_back(drawn_until_s_);
  }
}

std::vector<double> Lighting::switch_times_until(double time_s) const {
  extend_to(time_s);
  std::vector<double> out;
  for (double t : switches_s_) {
    if (t > time_s) break;
    out.push_back(t);
  }
  return out;
}

LightState Lighting::at(double time_s) const {
  LightState state;
  extend_to(time_s);
  const auto switched = std::upper_bound(switches_s_.begin(), switches_s_.end(), time_s);
  state.lamp_on = (switched - switches_s_.begin()) % 2 == 1;

  // The flicker of one frame: a hash of the seed and the time's bits, so a frame rendered twice
  // reads the same.
  std::uint64_t bits = 0;
  std::memcpy(&bits, &time_s, sizeof bits);
  Rng flicker(stream_seed(seed_, Stream::kLightFlicker, bits));

  const double drift =
      spec_.drift_fraction * std::sin(kTwoPi * time_s / spec_.drift_period_s + drift_phase_rad_);
  // The lamp adds step_fraction of the room's light; base gain 1 with the lamp off.
  state.gain = (1.0 + drift) * (state.lamp_on ? 1.0 + spec_.step_fraction : 1.0) *
               (1.0 + spec_.flicker_fraction * std::clamp(flicker.normal(), -3.0, 3.0));
  state.offset_grey =
      spec_.offset_grey * std::sin(kTwoPi * time_s / spec_.offset_period_s + offset_phase_rad_);
  return state;
}

}  // namespace relay::sim_conveyor

#include "relay/sim_conveyor/belt_speed.hpp"

#include <algorithm>
#include <cmath>

namespace relay::sim_conveyor {

BeltSpeed::BeltSpeed(const BeltSpec& spec, std::uint64_t seed)
    : nominal_mm_s_(spec.speed_mm_s),
      jitter_(spec.jitter),
      keep_per_tick_(std::exp(-kTickS / spec.jitter.time_constant_s)),
      drive_per_tick_(spec.jitter.stddev_fraction *
                      std::sqrt(1.0 - keep_per_tick_ * keep_per_tick_)),
      rng_(stream_seed(seed, Stream::kBeltSpeed)) {
  // Start from the walk's stationary spread, so the first seconds are like any others.
  fraction_ = std::clamp(jitter_.stddev_fraction * rng_.normal(), -jitter_.limit_fraction,
                         jitter_.limit_fraction);
}

void BeltSpeed::tick() {
  fraction_ = std::clamp(keep_per_tick_ * fraction_ + drive_per_tick_ * rng_.normal(),
                         -jitter_.limit_fraction, jitter_.limit_fraction);
}

double BeltSpeed::advance(double dt_s) {
  // Steps that end within a nanosecond of a tick count as reaching it: 1/30 s steps summed in
  // floating point must not slip a tick against 1/100 s steps.
  constexpr double kSlack_s = 1e-9;
  double travelled_mm = 0.0;
  while (dt_s > 0.0) {
    const double left_in_tick_s = kTickS - into_tick_s_;
    const double step_s = std::min(dt_s, left_in_tick_s);
    travelled_mm += speed_mm_s() * step_s;
    dt_s -= step_s;
    into_tick_s_ += step_s;
    if (into_tick_s_ >= kTickS - kSlack_s) {
      into_tick_s_ = 0.0;
      tick();
      if (dt_s < kSlack_s) break;
    }
  }
  return travelled_mm;
}

}  // namespace relay::sim_conveyor

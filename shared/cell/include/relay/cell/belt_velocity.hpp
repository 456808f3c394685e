#pragma once

#include <cstddef>
#include <span>

#include "relay/cell/cell_error.hpp"
#include "relay/cell/cell_points.hpp"
#include "relay/cell/part_motion.hpp"

namespace relay::cell {

// One observation of a part's centre on the belt.
struct TrackSample {
  double time_s = 0.0;
  PlanePoint position;
};

// A straight-line, constant-velocity fit of a track.
struct BeltVelocityFit {
  // Position and velocity; t0_s is the mean sample time, where the fitted position is least
  // uncertain and its error is uncorrelated with the velocity's.
  PartMotion motion;
  double speed_mm_s = 0.0;
  double rms_residual_mm = 0.0;  // root mean square distance of the samples from the fitted line
  std::size_t sample_count = 0;

  PlanePoint position_at(double time_s) const { return motion.position_at(time_s); }
};

// Least squares of x(t) and y(t) over every sample, not a difference of two frames: one badly
// segmented frame moves a two-point speed by its full error, a fit over n frames by about 1/n of
// it. Samples need not be in time order. Refuses fewer than two samples (kTooFewSamples), a
// non-finite time or coordinate (kNonFinite, naming the sample) and tracks whose samples all
// share one time (kSameTimes).
CellResult<BeltVelocityFit> fit_belt_velocity(std::span<const TrackSample> samples);

}  // namespace relay::cell

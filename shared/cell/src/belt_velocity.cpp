#include "relay/cell/belt_velocity.hpp"

#include <cmath>
#include <string>

#include "figure_text.hpp"

namespace relay::cell {

CellResult<BeltVelocityFit> fit_belt_velocity(std::span<const TrackSample> samples) {
  const std::size_t n = samples.size();
  if (n < 2) {
    return cell_error(CellErrorCode::kTooFewSamples,
                      "belt velocity: need at least 2 samples, got " + std::to_string(n));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const TrackSample& s = samples[i];
    if (!std::isfinite(s.time_s) || !std::isfinite(s.position.x_mm) ||
        !std::isfinite(s.position.y_mm)) {
      return cell_error(CellErrorCode::kNonFinite,
                        "belt velocity: sample " + std::to_string(i) + " is not finite");
    }
  }
  const double count = static_cast<double>(n);
  double mean_t = 0.0;
  double mean_x = 0.0;
  double mean_y = 0.0;
  for (const TrackSample& s : samples) {
    mean_t += s.time_s;
    mean_x += s.position.x_mm;
    mean_y += s.position.y_mm;
  }
  mean_t /= count;
  mean_x /= count;
  mean_y /= count;
  // Centred sums: timestamps are often seconds since the epoch, where t * t would lose the
  // frame-to-frame differences to rounding.
  double stt = 0.0;
  double stx = 0.0;
  double sty = 0.0;
  for (const TrackSample& s : samples) {
    const double dt = s.time_s - mean_t;
    stt += dt * dt;
    stx += dt * (s.position.x_mm - mean_x);
    sty += dt * (s.position.y_mm - mean_y);
  }
  if (!(stt > 0.0)) {
    return cell_error(CellErrorCode::kSameTimes,
                      "belt velocity: all " + std::to_string(n) +
                          " samples are at t = " + detail::figure(samples[0].time_s) + " s");
  }
  BeltVelocityFit fit;
  fit.motion.t0_s = mean_t;
  fit.motion.position = {mean_x, mean_y};
  fit.motion.velocity = {stx / stt, sty / stt};
  fit.speed_mm_s = speed_mm_s(fit.motion.velocity);
  double sum_squares = 0.0;
  for (const TrackSample& s : samples) {
    const PlanePoint fitted = fit.motion.position_at(s.time_s);
    const double ex = s.position.x_mm - fitted.x_mm;
    const double ey = s.position.y_mm - fitted.y_mm;
    sum_squares += ex * ex + ey * ey;
  }
  fit.rms_residual_mm = std::sqrt(sum_squares / count);
  fit.sample_count = n;
  return fit;
}

}  // namespace relay::cell

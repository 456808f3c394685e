#include "relay/cell/work_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "figure_text.hpp"

namespace relay::cell {
namespace {

using detail::figure;

void require_bounds(double min_mm, double max_mm, const char* axis) {
  if (!std::isfinite(min_mm) || !std::isfinite(max_mm) || !(min_mm < max_mm)) {
    throw std::invalid_argument(std::string("WorkVolume: ") + axis +
                                " bounds must be finite with min < max, got " + figure(min_mm) +
                                " .. " + figure(max_mm) + " mm");
  }
}

// The open interval of times in which position + velocity * dt lies strictly between the bounds
// on one axis; empty is begin >= end.
TimeInterval slab(double position_mm, double velocity_mm_s, double min_mm, double max_mm) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (velocity_mm_s == 0.0) {
    if (position_mm > min_mm && position_mm < max_mm) return {-kInf, kInf};
    return {0.0, 0.0};
  }
  const double to_min_s = (min_mm - position_mm) / velocity_mm_s;
  const double to_max_s = (max_mm - position_mm) / velocity_mm_s;
  return {std::min(to_min_s, to_max_s), std::max(to_min_s, to_max_s)};
}

}  // namespace

WorkVolume::WorkVolume(double x_min_mm, double x_max_mm, double y_min_mm, double y_max_mm)
    : x_min_mm_(x_min_mm), x_max_mm_(x_max_mm), y_min_mm_(y_min_mm), y_max_mm_(y_max_mm) {
  require_bounds(x_min_mm, x_max_mm, "x");
  require_bounds(y_min_mm, y_max_mm, "y");
}

WorkVolume WorkVolume::from_pixels(ImagePoint corner_a, ImagePoint corner_b,
                                   const PixelScale& scale) {
  const PlanePoint a = scale.to_plane(corner_a);
  const PlanePoint b = scale.to_plane(corner_b);
  return WorkVolume(std::min(a.x_mm, b.x_mm), std::max(a.x_mm, b.x_mm), std::min(a.y_mm, b.y_mm),
                    std::max(a.y_mm, b.y_mm));
}

bool WorkVolume::contains(PlanePoint point) const {
  return x_min_mm_ < point.x_mm && point.x_mm < x_max_mm_ && y_min_mm_ < point.y_mm &&
         point.y_mm < y_max_mm_;
}

bool WorkVolume::contains(ImagePoint point, const PixelScale& scale) const {
  return contains(scale.to_plane(point));
}

std::optional<TimeInterval> WorkVolume::crossing(const PartMotion& part) const {
  if (!std::isfinite(part.t0_s) || !std::isfinite(part.position.x_mm) ||
      !std::isfinite(part.position.y_mm) || !std::isfinite(part.velocity.vx_mm_s) ||
      !std::isfinite(part.velocity.vy_mm_s)) {
    return std::nullopt;
  }
  const TimeInterval x = slab(part.position.x_mm, part.velocity.vx_mm_s, x_min_mm_, x_max_mm_);
  const TimeInterval y = slab(part.position.y_mm, part.velocity.vy_mm_s, y_min_mm_, y_max_mm_);
  const double begin_s = std::max(x.begin_s, y.begin_s);
  const double end_s = std::min(x.end_s, y.end_s);
  if (!(begin_s < end_s)) return std::nullopt;
  return TimeInterval{part.t0_s + begin_s, part.t0_s + end_s};
}

}  // namespace relay::cell

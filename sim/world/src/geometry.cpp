#include "relay/sim_world/geometry.hpp"

#include <algorithm>
#include <limits>

namespace relay::sim_world {

std::optional<double> ray_segment(Vec2 origin, Vec2 direction, Vec2 a, Vec2 b) {
  const Vec2 edge = b - a;
  const double denominator = cross(direction, edge);
  if (std::abs(denominator) < 1e-12) return std::nullopt;  // parallel: grazing rays miss
  const Vec2 to_a = a - origin;
  const double t = cross(to_a, edge) / denominator;
  const double u = cross(to_a, direction) / denominator;
  if (t < 0.0 || u < 0.0 || u > 1.0) return std::nullopt;
  return t;
}

std::optional<double> ray_circle(Vec2 origin, Vec2 direction, Vec2 center, double radius) {
  const Vec2 oc = origin - center;
  const double b = dot(oc, direction);
  const double c = dot(oc, oc) - radius * radius;
  const double discriminant = b * b - c;
  if (discriminant < 0.0) return std::nullopt;
  const double root = std::sqrt(discriminant);
  const double near = -b - root;
  if (near >= 0.0) return near;
  const double far = -b + root;  // origin inside the circle: the wall seen from inside
  if (far >= 0.0) return far;
  return std::nullopt;
}

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double length_sq = dot(ab, ab);
  const double t = length_sq > 0.0 ? std::clamp(dot(p - a, ab) / length_sq, 0.0, 1.0) : 0.0;
  return norm(p - (a + ab * t));
}

namespace {
bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = cross(b - a, c - a);
  const double d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c);
  const double d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

template <typename F>
void for_each_edge(std::span<const Vec2> polygon, F&& f) {
  if (polygon.size() == 2) {
    f(polygon[0], polygon[1]);
    return;
  }
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    f(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
}
}  // namespace

double segment_segment_distance(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (segments_intersect(a, b, c, d)) return 0.0;
  return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d),
                   point_segment_distance(c, a, b), point_segment_distance(d, a, b)});
}

bool point_in_polygon(Vec2 p, std::span<const Vec2> polygon) {
  if (polygon.size() < 3) return false;
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2 a = polygon[i];
    const Vec2 b = polygon[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) {
      inside = !inside;
    }
  }
  return inside;
}

double polygon_polygon_distance(std::span<const Vec2> a, std::span<const Vec2> b) {
  if (!a.empty() && point_in_polygon(a.front(), b)) return 0.0;
  if (!b.empty() && point_in_polygon(b.front(), a)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for_each_edge(a, [&](Vec2 p, Vec2 q) {
    for_each_edge(
        b, [&](Vec2 r, Vec2 s) { best = std::min(best, segment_segment_distance(p, q, r, s)); });
  });
  return best;
}

double polygon_circle_distance(std::span<const Vec2> polygon, Vec2 center, double radius) {
  if (point_in_polygon(center, polygon)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for_each_edge(polygon, [&](Vec2 p, Vec2 q) {
    best = std::min(best, point_segment_distance(center, p, q));
  });
  return std::max(0.0, best - radius);
}

std::vector<Vec2> rectangle_corners(const Pose2D& pose, double length_m, double width_m) {
  const double hx = length_m / 2.0;
  const double hy = width_m / 2.0;
  return {pose.transform({hx, hy}), pose.transform({-hx, hy}), pose.transform({-hx, -hy}),
          pose.transform({hx, -hy})};
}

}  // namespace relay::sim_world

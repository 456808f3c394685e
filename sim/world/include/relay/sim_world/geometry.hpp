#pragma once

#include <cmath>
#include <optional>
#include <span>
#include <vector>

namespace relay::sim_world {

// World frame: x/y in metres, yaw counter-clockwise from +x (REP-103).
struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  friend Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Vec2 operator*(Vec2 a, double s) { return {a.x * s, a.y * s}; }
  friend bool operator==(Vec2 a, Vec2 b) = default;
};

inline double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
inline double cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
inline double norm(Vec2 a) {
  return std::hypot(a.x, a.y);
}
inline Vec2 rotate(Vec2 v, double yaw_rad) {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

struct Pose2D {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;

  Vec2 position() const { return {x_m, y_m}; }
  // `local` expressed in this pose's frame, returned in the parent frame.
  Vec2 transform(Vec2 local) const { return position() + rotate(local, yaw_rad); }
  Pose2D compose(const Pose2D& child) const {
    const Vec2 p = transform({child.x_m, child.y_m});
    return {p.x, p.y, yaw_rad + child.yaw_rad};
  }
};

// Distance along the ray origin + t * unit_direction to the first hit, if any (t >= 0).
std::optional<double> ray_segment(Vec2 origin, Vec2 direction, Vec2 a, Vec2 b);
std::optional<double> ray_circle(Vec2 origin, Vec2 direction, Vec2 center, double radius);

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b);
double segment_segment_distance(Vec2 a, Vec2 b, Vec2 c, Vec2 d);
bool point_in_polygon(Vec2 p, std::span<const Vec2> polygon);
// 0 when the shapes touch or overlap. A two-vertex "polygon" is a segment (a wall).
double polygon_polygon_distance(std::span<const Vec2> a, std::span<const Vec2> b);
double polygon_circle_distance(std::span<const Vec2> polygon, Vec2 center, double radius);

// Corners of a rectangle centred on `pose`, length along its x axis, counter-clockwise.
std::vector<Vec2> rectangle_corners(const Pose2D& pose, double length_m, double width_m);

}  // namespace relay::sim_world

#include "relay/dbcli/scan_rows.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include "relay/time_text.hpp"

namespace relay::dbcli {

namespace {

std::string iso_time(std::chrono::system_clock::time_point t) {
  return to_timestamptz(std::chrono::time_point_cast<std::chrono::microseconds>(t));
}

}  // namespace

Transmission make_transmission(std::int32_t robot_id, std::int64_t scan_seq, int points,
                               unsigned seed) {
  std::mt19937 rng(seed + static_cast<unsigned>(scan_seq));
  std::normal_distribution<double> noise(0.0, 15.0);
  Transmission t;
  t.robot_id = robot_id;
  t.scan_seq = scan_seq;
  t.sensor_time_ms = static_cast<std::int32_t>((scan_seq * 25) & 0xFFFFFF);
  const auto now = std::chrono::system_clock::now();
  t.host_time = iso_time(now);
  t.points.reserve(points);
  // A 6 m x 4 m room with the sensor 1.5 m from the front wall, seen over 270 degrees.
  const double half_w = 2000.0, front = 1500.0, back = 4500.0;
  for (int i = 0; i < points; ++i) {
    const double angle = (i - (points - 1) / 2.0) * (270.0 / (points - 1)) * std::numbers::pi / 180;
    const double c = std::cos(angle), s = std::sin(angle);
    double r = 1e9;
    if (c > 1e-9) r = std::min(r, front / c);
    if (c < -1e-9) r = std::min(r, back / -c);
    if (std::fabs(s) > 1e-9) r = std::min(r, half_w / std::fabs(s));
    ScanPoint p;
    p.step = i;
    p.data_mm = static_cast<std::int32_t>(std::clamp(r + noise(rng), 20.0, 30000.0));
    p.timestamp_ms = t.sensor_time_ms;
    p.time = iso_time(now + std::chrono::microseconds(i * 25000 / points));
    t.points.push_back(std::move(p));
  }
  return t;
}

}  // namespace relay::dbcli

#include "history_generator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "relay/scan_packing.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::dbcli::history {

namespace {

constexpr std::int64_t kScanPeriodUs = 25000;
constexpr std::int64_t kOdometryPeriodUs = 50000;
constexpr std::int64_t kMotorPeriodUs = 50000;
constexpr std::int64_t kDetectionPeriodUs = 100000;
constexpr std::int64_t kCommandPeriodUs = 100000;
// Streams are offset from each other as independent devices would be.
constexpr std::int64_t kMotorOffsetUs = 10000;
constexpr std::int64_t kDetectionOffsetUs = 30000;
constexpr std::int64_t kCommandOffsetUs = 5000;
constexpr std::int64_t kFaultEveryUs = 1800LL * 1000000;
constexpr std::int64_t kFaultLengthUs = 2LL * 1000000;
constexpr std::int64_t kLinkLossEveryUs = 7200LL * 1000000;

constexpr std::int32_t kNoEchoCode = 1;  // SCIP error code below 20 mm: no object in range
constexpr double kMaxRangeM = 25.0;
constexpr double kNoiseLimitMm = 40.0;  // the UST-10LX accuracy
constexpr double kLaserMountM = 0.300;  // front edge of the 600 x 450 mm platform
constexpr double kWheelRadiusM = 0.076;
constexpr double kHalfBaseTrackM = (0.600 + 0.450) / 2;

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// SplitMix64: cheap, and seeded per scan so that any scan can be made on its own.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return mix(state_ += 0x9E3779B97F4A7C15ULL); }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double between(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_;
};

// 4096 standard normal values (Box-Muller from a fixed seed): a table lookup per beam instead of
// a logarithm and a square root, and the same values on every platform.
const std::array<double, 4096>& normal_table() {
  static const std::array<double, 4096> table = [] {
    std::array<double, 4096> t{};
    Rng rng(12345);
    for (std::size_t i = 0; i < t.size(); i += 2) {
      const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
      const double r = std::sqrt(-2.0 * std::log(u1));
      t[i] = r * std::cos(2 * std::numbers::pi * u2);
      t[i + 1] = r * std::sin(2 * std::numbers::pi * u2);
    }
    return t;
  }();
  return table;
}

struct BeamTable {
  std::array<double, kBeams> cos{}, sin{};
};
const BeamTable& beams() {
  static const BeamTable table = [] {
    BeamTable b;
    for (int i = 0; i < kBeams; ++i) {
      const double a = kAngleMinRad + i * kAngleStepRad;
      b.cos[i] = std::cos(a);
      b.sin[i] = std::sin(a);
    }
    return b;
  }();
  return table;
}

TimePoint at(TimePoint start, std::int64_t us) {
  return start + std::chrono::microseconds(us);
}

// First index j >= 0 with j * period + offset >= from_us.
std::int64_t first_index(std::int64_t from_us, std::int64_t period_us, std::int64_t offset_us) {
  const std::int64_t d = from_us - offset_us;
  if (d <= 0) return 0;
  return (d + period_us - 1) / period_us;
}

}  // namespace

std::int64_t rows_in(std::int64_t duration_us, std::int64_t period_us) {
  return duration_us <= 0 ? 0 : (duration_us + period_us - 1) / period_us;
}

void HistoryChunk::clear() {
  scans.clear();
  odometry.clear();
  motor.clear();
  detections.clear();
  events.clear();
  commands.clear();
  acks.clear();
}

std::size_t HistoryChunk::rows() const {
  return scans.size() + odometry.size() + motor.size() + detections.size() + events.size() +
         commands.size() + acks.size();
}

ScanRow make_scan_row(std::int32_t robot_id, std::int64_t scan_seq, TimePoint host_time,
                      const std::vector<std::int32_t>& ranges_mm) {
  ScanRow row;
  row.robot_id = robot_id;
  row.scan_seq = scan_seq;
  row.host_time = host_time;
  row.summary = summarize_scan(ranges_mm, kStartStep, kAngleMinRad, kAngleStepRad);
  row.ranges_packed = pack_scan_values(ranges_mm);
  return row;
}

RobotHistory::RobotHistory(std::int32_t robot_id, TimePoint start, std::uint64_t seed)
    : robot_id_(robot_id), start_(start), seed_(mix(seed ^ (std::uint64_t(robot_id) << 32))) {
  Rng rng(seed_);
  width_m_ = rng.between(6.0, 14.0);
  depth_m_ = rng.between(4.0, 9.0);
  door_from_m_ = rng.between(0.5, width_m_ - 1.5);
  door_to_m_ = door_from_m_ + 1.0;
  path_ax_m_ = width_m_ / 2 - 1.2;
  path_ay_m_ = depth_m_ / 2 - 1.2;
  path_wx_ = 2 * std::numbers::pi / rng.between(150.0, 250.0);
  path_wy_ = path_wx_ * rng.between(1.3, 1.7);
  path_phase_ = rng.between(0.0, 2 * std::numbers::pi);
  // Pillars stand by the side walls, outside the band the robot drives in (1.2 m from the
  // walls), so that it passes them rather than through them.
  for (int i = 0; i < 2; ++i) {
    circles_.push_back({rng.between(1.0, width_m_ - 1.0), i == 0 ? 0.45 : depth_m_ - 0.45,
                        rng.between(0.15, 0.25), 0, 0, 0, 0, 0});
  }
  // People walk up and down along the two long walls, about 0.3-1 m/s, and pass the robot
  // when it comes to the edge of its band.
  for (int i = 0; i < 2; ++i) {
    circles_.push_back({width_m_ / 2, i == 0 ? 0.6 : depth_m_ - 0.6, 0.20, width_m_ / 2 - 0.6, 0,
                        2 * std::numbers::pi / rng.between(20.0, 60.0), 0,
                        rng.between(0.0, 2 * std::numbers::pi)});
  }
  sensor_offset_ms_ = static_cast<std::int32_t>(rng.next() & 0xFFFFFF);
}

RobotHistory::Pose RobotHistory::pose_at(double t) const {
  const double cx = width_m_ / 2, cy = depth_m_ / 2;
  const double px = path_wx_ * t + path_phase_, py = path_wy_ * t;
  const double x = cx + path_ax_m_ * std::sin(px), y = cy + path_ay_m_ * std::sin(py);
  const double dx = path_ax_m_ * path_wx_ * std::cos(px), dy = path_ay_m_ * path_wy_ * std::cos(py);
  const double ddx = -path_ax_m_ * path_wx_ * path_wx_ * std::sin(px);
  const double ddy = -path_ay_m_ * path_wy_ * path_wy_ * std::sin(py);
  const double speed2 = dx * dx + dy * dy;
  // Where the path's speed vanishes (both turning points at once) the heading is kept.
  const double theta = speed2 > 1e-12 ? std::atan2(dy, dx) : 0.0;
  const double wz = speed2 > 1e-12 ? (dx * ddy - dy * ddx) / speed2 : 0.0;
  return {x, y, theta, std::sqrt(speed2), wz};
}

std::int64_t RobotHistory::fault_start_us(std::int64_t k) const {
  return k * kFaultEveryUs + 300LL * 1000000 +
         static_cast<std::int64_t>(mix(seed_ ^ 0xFA17 ^ static_cast<std::uint64_t>(k)) %
                                   (1200ULL * 1000000));
}

std::int64_t RobotHistory::fault_at(std::int64_t t_us) const {
  const std::int64_t f = fault_start_us(t_us / kFaultEveryUs);
  return t_us >= f && t_us < f + kFaultLengthUs ? f : -1;
}

void RobotHistory::cast(double t, std::uint64_t noise_seed,
                        std::vector<std::int32_t>& ranges_mm) const {
  const Pose p = pose_at(t);
  const double c = std::cos(p.theta_rad), s = std::sin(p.theta_rad);
  const double lx = p.x_m + kLaserMountM * c, ly = p.y_m + kLaserMountM * s;
  struct Disc {
    double x, y, r2;
  };
  std::array<Disc, 8> discs{};
  std::size_t n = 0;
  for (const Circle& k : circles_) {
    if (n == discs.size()) break;
    const double x = k.x0_m + k.ax_m * std::sin(k.wx_radps * t + k.phase_rad);
    const double y = k.y0_m + k.ay_m * std::sin(k.wy_radps * t + 2 * k.phase_rad);
    discs[n++] = {x - lx, y - ly, k.radius_m * k.radius_m};
  }
  const BeamTable& b = beams();
  const std::array<double, 4096>& normal = normal_table();
  Rng rng(noise_seed);
  ranges_mm.resize(kBeams);
  const double corridor_y = depth_m_ + 3.0;
  for (int i = 0; i < kBeams; ++i) {
    const double dx = b.cos[i] * c - b.sin[i] * s, dy = b.cos[i] * s + b.sin[i] * c;
    const double tx = dx > 1e-12    ? (width_m_ - lx) / dx
                      : dx < -1e-12 ? -lx / dx
                                    : std::numeric_limits<double>::infinity();
    double ty = dy > 1e-12    ? (depth_m_ - ly) / dy
                : dy < -1e-12 ? -ly / dy
                              : std::numeric_limits<double>::infinity();
    if (dy > 1e-12 && ty < tx) {
      const double hit_x = lx + ty * dx;
      // Through the doorway the beam reaches the corridor's far wall.
      if (hit_x > door_from_m_ && hit_x < door_to_m_) ty = (corridor_y - ly) / dy;
    }
    double range = std::min(tx, ty);
    for (std::size_t k = 0; k < n; ++k) {
      const double along = discs[k].x * dx + discs[k].y * dy;
      if (along <= 0) continue;
      const double off2 = discs[k].x * discs[k].x + discs[k].y * discs[k].y - along * along;
      if (off2 >= discs[k].r2) continue;
      const double hit = along - std::sqrt(discs[k].r2 - off2);
      if (hit > 0 && hit < range) range = hit;
    }
    const std::uint64_t r = rng.next();
    // Dark or glancing surfaces return no echo now and then.
    if (range > kMaxRangeM || (r >> 52) < 16) {
      ranges_mm[i] = kNoEchoCode;
      continue;
    }
    const double noise = std::clamp(10.0 * normal[r & 4095], -kNoiseLimitMm, kNoiseLimitMm);
    ranges_mm[i] = std::max<std::int32_t>(20, static_cast<std::int32_t>(range * 1000.0 + noise));
  }
}

void RobotHistory::scan_ranges(std::int64_t index, std::vector<std::int32_t>& ranges_mm) const {
  cast(static_cast<double>(index * kScanPeriodUs) / 1e6, seed_ ^ mix(index), ranges_mm);
}

void RobotHistory::generate(std::int64_t from_us, std::int64_t to_us, bool with_commands,
                            HistoryChunk& out) const {
  std::vector<std::int32_t> ranges;
  for (std::int64_t j = first_index(from_us, kScanPeriodUs, 0); j * kScanPeriodUs < to_us; ++j) {
    scan_ranges(j, ranges);
    // The host stamps a scan when it has read it: up to 1.5 ms after the nominal time.
    const std::int64_t jitter = static_cast<std::int64_t>(mix(seed_ ^ 0x5CA7 ^ j) % 1500);
    ScanRow row = make_scan_row(robot_id_, j + 1, at(start_, j * kScanPeriodUs + jitter), ranges);
    row.sensor_time_ms = static_cast<std::int32_t>((sensor_offset_ms_ + j * 25) & 0xFFFFFF);
    out.scans.push_back(std::move(row));
  }
  for (std::int64_t j = first_index(from_us, kOdometryPeriodUs, 0); j * kOdometryPeriodUs < to_us;
       ++j) {
    const double t = static_cast<double>(j * kOdometryPeriodUs) / 1e6;
    const Pose p = pose_at(t);
    out.odometry.push_back({robot_id_, at(start_, j * kOdometryPeriodUs), p.x_m, p.y_m, p.theta_rad,
                            p.speed_mps, 0.0, p.wz_radps});
  }
  for (std::int64_t j = first_index(from_us, kMotorPeriodUs, kMotorOffsetUs);
       j * kMotorPeriodUs + kMotorOffsetUs < to_us; ++j) {
    const std::int64_t t_us = j * kMotorPeriodUs + kMotorOffsetUs;
    const Pose p = pose_at(static_cast<double>(t_us) / 1e6);
    const bool fault = fault_at(t_us) >= 0;
    // Forward-push wheel speeds of the X arrangement (relay/mecanum), motor 1..4 = RL, RR, FL,
    // FR; the body moves along its heading, so vy = 0.
    const double k = kHalfBaseTrackM * p.wz_radps;
    const std::array<double, 4> wheel_mps = {p.speed_mps - k, p.speed_mps + k, p.speed_mps - k,
                                             p.speed_mps + k};
    const std::uint64_t r = mix(seed_ ^ 0x3070 ^ t_us);
    for (int w = 0; w < 4; ++w) {
      MotorRow row;
      row.robot_id = robot_id_;
      row.time = at(start_, t_us);
      row.wheel = static_cast<std::int16_t>(w + 1);
      row.target_rpm = fault ? 0.0 : wheel_mps[w] / (2 * std::numbers::pi * kWheelRadiusM) * 60;
      row.velocity_rpm =
          fault ? 0.0 : row.target_rpm + 0.5 * normal_table()[(r >> (w * 12)) & 4095];
      row.statusword = fault && w == 2 ? 0x0218 : 0x0237;
      if (fault && w == 2) {
        row.has_fault = true;
        row.fault_code = 0x2310;
        row.fault_text = "overcurrent";
      }
      out.motor.push_back(std::move(row));
    }
  }
  for (std::int64_t f = first_index(from_us, kDetectionPeriodUs, kDetectionOffsetUs);
       f * kDetectionPeriodUs + kDetectionOffsetUs < to_us; ++f) {
    const std::int64_t t_us = f * kDetectionPeriodUs + kDetectionOffsetUs;
    const double t = static_cast<double>(t_us) / 1e6;
    const Pose p = pose_at(t);
    const double c = std::cos(p.theta_rad), s = std::sin(p.theta_rad);
    int moving = 0, obstacles = 0;
    auto box = [&](double bearing, double dist, double w_m, double h_m, DetectionRow& d) {
      d.box_w = std::clamp(static_cast<int>(550 * w_m / dist), 4, 640);
      d.box_h = std::clamp(static_cast<int>(550 * h_m / dist), 4, 480);
      d.box_x = std::clamp(static_cast<int>(320 - 550 * std::tan(bearing)) - d.box_w / 2, 0, 639);
      d.box_y = std::clamp(240 - d.box_h / 2, 0, 479);
    };
    for (std::size_t k = 0; k < circles_.size(); ++k) {
      const Circle& o = circles_[k];
      const double x = o.x0_m + o.ax_m * std::sin(o.wx_radps * t + o.phase_rad) - p.x_m;
      const double y = o.y0_m + o.ay_m * std::sin(o.wy_radps * t + 2 * o.phase_rad) - p.y_m;
      const double fx = x * c + y * s, fy = -x * s + y * c;  // in the robot's frame
      const double dist = std::hypot(fx, fy), bearing = std::atan2(fy, fx);
      const bool person = o.ax_m > 0;
      if (fx <= 0.3 || std::fabs(bearing) > 0.61 || dist > (person ? 6.0 : 3.0)) continue;
      DetectionRow d;
      d.robot_id = robot_id_;
      d.frame_seq = f + 1;
      d.kind = person ? "moving" : "obstacle";
      d.idx = person ? moving++ : obstacles++;
      d.time = at(start_, t_us);
      box(bearing, dist, 2 * o.radius_m, person ? 1.7 : 2.5, d);
      d.score = 0.5 + 0.5 * (1.0 - dist / 6.0);
      out.detections.push_back(std::move(d));
    }
    // The docking marker on the right-hand wall, half way along it.
    const double mx = width_m_ - p.x_m, my = depth_m_ / 2 - p.y_m;
    const double fx = mx * c + my * s, fy = -mx * s + my * c;
    const double dist = std::hypot(fx, fy), bearing = std::atan2(fy, fx);
    if (fx > 0.3 && std::fabs(bearing) < 0.61 && dist < 5.0) {
      DetectionRow d;
      d.robot_id = robot_id_;
      d.frame_seq = f + 1;
      d.kind = "target";
      d.time = at(start_, t_us);
      box(bearing, dist, 0.3, 0.3, d);
      d.corners =
          std::vector<double>{double(d.box_x), double(d.box_y),           double(d.box_x + d.box_w),
                              double(d.box_y), double(d.box_x + d.box_w), double(d.box_y + d.box_h),
                              double(d.box_x), double(d.box_y + d.box_h)};
      d.score = 0.92;
      d.inliers = 30 + static_cast<int>(120 / dist);
      out.detections.push_back(std::move(d));
    }
  }
  // Events: the start, each drive fault with its reset, a lost database link now and then.
  if (from_us <= 0 && to_us > 0) out.events.push_back({robot_id_, start_, "started", "bench"});
  for (std::int64_t k = std::max<std::int64_t>(0, from_us / kFaultEveryUs - 1);
       k * kFaultEveryUs < to_us; ++k) {
    const std::int64_t f = fault_start_us(k);
    if (f >= from_us && f < to_us) {
      out.events.push_back(
          {robot_id_, at(start_, f), "drive_fault", "motor 3: 0x2310 overcurrent"});
    }
    if (f + kFaultLengthUs >= from_us && f + kFaultLengthUs < to_us) {
      out.events.push_back({robot_id_, at(start_, f + kFaultLengthUs), "fault_reset", "operator"});
    }
  }
  for (std::int64_t k = std::max<std::int64_t>(0, from_us / kLinkLossEveryUs - 1);
       k * kLinkLossEveryUs < to_us; ++k) {
    const std::int64_t lost = k * kLinkLossEveryUs + 3600LL * 1000000 + 123456;
    if (lost >= from_us && lost < to_us) {
      out.events.push_back({robot_id_, at(start_, lost), "database_lost", "connection reset"});
    }
    if (lost + 1500000 >= from_us && lost + 1500000 < to_us) {
      out.events.push_back({robot_id_, at(start_, lost + 1500000), "database_back", ""});
    }
  }
  if (!with_commands) return;
  for (std::int64_t k = first_index(from_us, kCommandPeriodUs, kCommandOffsetUs);
       k * kCommandPeriodUs + kCommandOffsetUs < to_us; ++k) {
    const std::int64_t t_us = k * kCommandPeriodUs + kCommandOffsetUs;
    const Pose p = pose_at(static_cast<double>(t_us) / 1e6);
    CommandRow cmd{robot_id_,   k + 1, at(start_, t_us), at(start_, t_us + 500000),
                   p.speed_mps, 0.0,   p.wz_radps,       "follow_path"};
    const std::uint64_t r = mix(seed_ ^ 0xACC ^ t_us);
    AckRow ack;
    ack.robot_id = robot_id_;
    ack.seq = k + 1;
    ack.received_at = at(start_, t_us + 3000 + static_cast<std::int64_t>(r % 4000));
    if (fault_at(t_us) >= 0) {
      ack.status = "rejected";
      ack.reason = "drive fault";
    } else {
      ack.status = "executed";
      ack.executed_at = ack.received_at +
                        std::chrono::microseconds(500 + static_cast<std::int64_t>(r >> 40) % 1500);
    }
    out.commands.push_back(std::move(cmd));
    out.acks.push_back(std::move(ack));
  }
}

void smooth_noise_ranges(std::int64_t index, std::uint64_t seed,
                         std::vector<std::int32_t>& ranges_mm) {
  const double t = static_cast<double>(index) / kScanHz;
  const std::array<double, 4096>& normal = normal_table();
  Rng rng(mix(seed ^ 0x5300 ^ static_cast<std::uint64_t>(index)));
  ranges_mm.resize(kBeams);
  for (int i = 0; i < kBeams; ++i) {
    const double a = kAngleMinRad + i * kAngleStepRad;
    const double smooth = 3000 + 1200 * std::sin(2 * a + 0.05 * t) +
                          400 * std::sin(5 * a - 0.11 * t) + 150 * std::sin(13 * a + 0.3 * t);
    ranges_mm[i] = static_cast<std::int32_t>(smooth + 15.0 * normal[rng.next() & 4095]);
  }
}

std::vector<std::vector<std::int32_t>> simulator_scans(int count) {
  const std::filesystem::path file =
      std::filesystem::path(RELAY_SIM_WORLD_SCENARIO_DIR) / "corridor.json";
  std::vector<std::vector<std::int32_t>> scans;
  if (!std::filesystem::exists(file)) return scans;
  sim_world::World world = sim_world::World::load(file);
  constexpr double kDt = 1.0 / kScanHz;
  for (int i = 0; i < count; ++i) {
    const double t = i * kDt;
    // Turning slowly on the spot while rocking back and forth, so the scans sweep the corridor
    // without driving into its box.
    world.step(kDt, Twist{0.1 * std::sin(0.2 * t), 0.0, 0.25});
    const std::vector<std::uint32_t> raw = world.cast_scan();
    scans.emplace_back(raw.begin(), raw.end());
  }
  return scans;
}

}  // namespace relay::dbcli::history

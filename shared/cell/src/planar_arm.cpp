#include "relay/cell/planar_arm.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "figure_text.hpp"

namespace relay::cell {
namespace {

using detail::figure;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Relative slack on the reach test, so that a target computed by forward kinematics at full
// stretch (or fully folded) is not refused for the last bit of rounding.
constexpr double kReachSlack = 1e-12;

void require_range(const JointRange& range, const char* name) {
  if (!std::isfinite(range.min_deg) || !std::isfinite(range.max_deg) ||
      !(range.min_deg <= range.max_deg)) {
    throw std::invalid_argument(std::string("ArmParams.") + name +
                                " must be finite with min_deg <= max_deg, got [" +
                                figure(range.min_deg) + ", " + figure(range.max_deg) + "]");
  }
}

// (-180, 180]
double wrap_deg(double angle_deg) {
  double wrapped = std::remainder(angle_deg, 360.0);
  if (wrapped <= -180.0) wrapped += 360.0;
  return wrapped;
}

// A revolute joint reaches the same direction at angle + k * 360; take the representative
// inside the range when there is one, the wrapped angle otherwise (and let the limit check
// report it).
double representative_in(double angle_deg, const JointRange& range) {
  const double wrapped = wrap_deg(angle_deg);
  for (double candidate : {wrapped, wrapped + 360.0, wrapped - 360.0}) {
    if (range.contains(candidate)) return candidate;
  }
  return wrapped;
}

std::string range_text(const JointRange& range) {
  return "[" + figure(range.min_deg) + ", " + figure(range.max_deg) + "]";
}

}  // namespace

std::string_view to_string(Joint joint) {
  switch (joint) {
    case Joint::kBase:
      return "base";
    case Joint::kShoulder:
      return "shoulder";
    case Joint::kElbow:
      return "elbow";
  }
  return "unknown joint";
}

std::string_view to_string(Elbow elbow) {
  switch (elbow) {
    case Elbow::kUp:
      return "elbow up";
    case Elbow::kDown:
      return "elbow down";
  }
  return "unknown elbow";
}

void validate(const ArmParams& params) {
  detail::require_positive(params.link1_m, "ArmParams.", "link1_m");
  detail::require_positive(params.link2_m, "ArmParams.", "link2_m");
  if (!std::isfinite(params.shoulder_height_m) || params.shoulder_height_m < 0.0) {
    throw std::invalid_argument("ArmParams.shoulder_height_m must be finite and >= 0, got " +
                                figure(params.shoulder_height_m));
  }
  require_range(params.base_range, "base_range");
  require_range(params.shoulder_range, "shoulder_range");
  require_range(params.elbow_range, "elbow_range");
  detail::require_positive(params.base_speed_deg_s, "ArmParams.", "base_speed_deg_s");
  detail::require_positive(params.shoulder_speed_deg_s, "ArmParams.", "shoulder_speed_deg_s");
  detail::require_positive(params.elbow_speed_deg_s, "ArmParams.", "elbow_speed_deg_s");
}

PlanarArm::PlanarArm(const ArmParams& params) : params_(params) {
  validate(params_);
}

double PlanarArm::min_reach_m() const {
  return std::abs(params_.link1_m - params_.link2_m);
}

ArmPlanePoint PlanarArm::forward(const JointAngles& joints) const {
  const double q1 = joints.shoulder_deg * kRadPerDeg;
  const double q12 = (joints.shoulder_deg + joints.elbow_deg) * kRadPerDeg;
  return {
      params_.link1_m * std::cos(q1) + params_.link2_m * std::cos(q12),
      params_.shoulder_height_m + params_.link1_m * std::sin(q1) + params_.link2_m * std::sin(q12)};
}

CellResult<ArmSolutions> PlanarArm::inverse(ArmPlanePoint target, double base_deg) const {
  if (!std::isfinite(target.radial_m) || !std::isfinite(target.height_m) ||
      !std::isfinite(base_deg)) {
    return cell_error(CellErrorCode::kNonFinite, "arm IK: target (" + figure(target.radial_m) +
                                                     ", " + figure(target.height_m) +
                                                     ") m or base " + figure(base_deg) +
                                                     " deg is not finite");
  }
  const double l1 = params_.link1_m;
  const double l2 = params_.link2_m;
  const double x = target.radial_m;
  const double z = target.height_m - params_.shoulder_height_m;
  const double r = std::hypot(x, z);
  const double max_r = l1 + l2;
  const double min_r = std::abs(l1 - l2);
  if (r > max_r * (1.0 + kReachSlack)) {
    return cell_error(CellErrorCode::kBeyondReach, "arm IK: target " + figure(r) +
                                                       " m from the shoulder, links reach " +
                                                       figure(max_r) + " m");
  }
  if (r < min_r * (1.0 - kReachSlack)) {
    return cell_error(CellErrorCode::kInsideReach, "arm IK: target " + figure(r) +
                                                       " m from the shoulder, nearer than " +
                                                       figure(min_r) + " m");
  }
  // cos and sin of the elbow from the law of cosines. The sine comes from the factored form
  // (reach left) * (reach beyond the folded arm) rather than sqrt(1 - cos^2), which keeps its
  // precision near full stretch, where 1 - cos^2 is a difference of nearly equal numbers.
  const double two_l1_l2 = 2.0 * l1 * l2;
  const double cos_q2 = std::clamp((r * r - l1 * l1 - l2 * l2) / two_l1_l2, -1.0, 1.0);
  const double outer = std::max(0.0, (max_r - r) * (max_r + r));
  const double inner = std::max(0.0, (r - min_r) * (r + min_r));
  const double sin_q2 = std::sqrt(outer * inner) / two_l1_l2;
  const double q2 = std::atan2(sin_q2, cos_q2);
  const double phi = std::atan2(z, x);
  const double offset = std::atan2(l2 * sin_q2, l1 + l2 * cos_q2);

  const double base = representative_in(base_deg, params_.base_range);
  auto solution = [&](Elbow elbow, double shoulder_rad, double elbow_rad) {
    ArmSolution s;
    s.elbow = elbow;
    s.joints.base_deg = base;
    s.joints.shoulder_deg = representative_in(shoulder_rad * kDegPerRad, params_.shoulder_range);
    s.joints.elbow_deg = elbow_rad * kDegPerRad;  // atan2 keeps it in [-180, 180]
    s.outside_limit = outside_limit(s.joints);
    return s;
  };
  // Elbow down bends link 2 counter-clockwise from link 1 (elbow_deg > 0), which puts the elbow
  // clockwise of, i.e. below, the shoulder-to-target line; elbow up is the mirror image.
  return ArmSolutions{solution(Elbow::kUp, phi + offset, -q2),
                      solution(Elbow::kDown, phi - offset, q2)};
}

std::optional<Joint> PlanarArm::outside_limit(const JointAngles& joints) const {
  if (!params_.base_range.contains(joints.base_deg)) return Joint::kBase;
  if (!params_.shoulder_range.contains(joints.shoulder_deg)) return Joint::kShoulder;
  if (!params_.elbow_range.contains(joints.elbow_deg)) return Joint::kElbow;
  return std::nullopt;
}

double PlanarArm::travel_time_s(const JointAngles& from, const JointAngles& to) const {
  return std::max({std::abs(to.base_deg - from.base_deg) / params_.base_speed_deg_s,
                   std::abs(to.shoulder_deg - from.shoulder_deg) / params_.shoulder_speed_deg_s,
                   std::abs(to.elbow_deg - from.elbow_deg) / params_.elbow_speed_deg_s});
}

double PlanarArm::max_travel_time_s() const {
  auto width = [](const JointRange& range) { return range.max_deg - range.min_deg; };
  return std::max({width(params_.base_range) / params_.base_speed_deg_s,
                   width(params_.shoulder_range) / params_.shoulder_speed_deg_s,
                   width(params_.elbow_range) / params_.elbow_speed_deg_s});
}

CellResult<ArmSolution> PlanarArm::fastest_solution(const ArmSolutions& solutions,
                                                    const JointAngles& from) const {
  const ArmSolution* best = nullptr;
  double best_s = 0.0;
  for (const ArmSolution* s : {&solutions.elbow_up, &solutions.elbow_down}) {
    if (!s->within_limits()) continue;
    const double travel_s = travel_time_s(from, s->joints);
    if (best == nullptr || travel_s < best_s) {
      best = s;
      best_s = travel_s;
    }
  }
  if (best != nullptr) return *best;
  auto describe = [&](const ArmSolution& s) {
    const Joint joint = *s.outside_limit;
    const double angle_deg = joint == Joint::kBase       ? s.joints.base_deg
                             : joint == Joint::kShoulder ? s.joints.shoulder_deg
                                                         : s.joints.elbow_deg;
    const JointRange& range = joint == Joint::kBase       ? params_.base_range
                              : joint == Joint::kShoulder ? params_.shoulder_range
                                                          : params_.elbow_range;
    return std::string(to_string(s.elbow)) + " needs " + std::string(to_string(joint)) + " " +
           figure(angle_deg) + " deg outside " + range_text(range);
  };
  return cell_error(CellErrorCode::kJointLimits, "arm IK: " + describe(solutions.elbow_up) + "; " +
                                                     describe(solutions.elbow_down));
}

}  // namespace relay::cell

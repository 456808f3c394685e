#include "relay/cell/interception.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "figure_text.hpp"
#include "relay/cell/pick_target.hpp"

namespace relay::cell {
namespace {

using detail::figure;

// A scan over a very long window coarsens its step rather than run for ever.
constexpr double kMaxScanSamples = 1e6;

enum class Reach : std::uint8_t { kOutside, kUnreachable, kLate, kInTime };

struct Candidate {
  Reach reach = Reach::kOutside;
  PlanePoint point;
  ArmSolution solution;
  double travel_s = 0.0;
  double slack_s = 0.0;  // travel_s - (t - now): > 0 means the arm would arrive after the part
  std::string refusal;   // why there is no solution, for kUnreachable
};

class Evaluator {
 public:
  Evaluator(const PartMotion& part, const JointAngles& current, double now_s,
            const CellLayout& layout, const PlanarArm& arm)
      : part_(part), current_(current), now_s_(now_s), layout_(layout), arm_(arm) {}

  Candidate at(double time_s) const {
    Candidate c;
    c.point = part_.position_at(time_s);
    if (!layout_.work_volume().contains(c.point)) return c;
    CellResult<PickTarget> target = pick_target(layout_, arm_, c.point);
    if (!target) {
      c.reach = Reach::kUnreachable;
      c.refusal = target.error().message;
      return c;
    }
    CellResult<ArmSolution> solution = arm_.fastest_solution(target->solutions, current_);
    if (!solution) {
      c.reach = Reach::kUnreachable;
      c.refusal = solution.error().message;
      return c;
    }
    c.solution = *solution;
    c.travel_s = arm_.travel_time_s(current_, c.solution.joints);
    c.slack_s = c.travel_s - (time_s - now_s_);
    c.reach = c.slack_s <= 0.0 ? Reach::kInTime : Reach::kLate;
    return c;
  }

 private:
  const PartMotion& part_;
  const JointAngles& current_;
  double now_s_;
  const CellLayout& layout_;
  const PlanarArm& arm_;
};

bool finite(const PartMotion& part) {
  return std::isfinite(part.t0_s) && std::isfinite(part.position.x_mm) &&
         std::isfinite(part.position.y_mm) && std::isfinite(part.velocity.vx_mm_s) &&
         std::isfinite(part.velocity.vy_mm_s);
}

bool finite(const JointAngles& joints) {
  return std::isfinite(joints.base_deg) && std::isfinite(joints.shoulder_deg) &&
         std::isfinite(joints.elbow_deg);
}

bool positive(double value) {
  return std::isfinite(value) && value > 0.0;
}

Interception result(const Candidate& c, double time_s, const CellLayout& layout) {
  return Interception{time_s, c.point, layout.scale().to_image(c.point), c.solution, c.travel_s};
}

}  // namespace

CellResult<Interception> plan_interception(const PartMotion& part, const JointAngles& current,
                                           double now_s, const CellLayout& layout,
                                           const PlanarArm& arm,
                                           const InterceptionOptions& options) {
  if (!finite(part) || !finite(current) || !std::isfinite(now_s)) {
    return cell_error(CellErrorCode::kNonFinite,
                      "interception: the part's motion, the arm's joints or now is not finite");
  }
  if (!positive(options.scan_step_s) || !positive(options.tolerance_s) ||
      !positive(options.horizon_s)) {
    return cell_error(CellErrorCode::kNotPositive,
                      "interception: scan_step_s, tolerance_s and horizon_s must be finite and "
                      "> 0, got " +
                          figure(options.scan_step_s) + ", " + figure(options.tolerance_s) + ", " +
                          figure(options.horizon_s));
  }
  const WorkVolume& volume = layout.work_volume();
  const std::optional<TimeInterval> inside = volume.crossing(part);
  if (!inside) {
    return cell_error(CellErrorCode::kOutsideWorkVolume,
                      "interception: the part's path through (" + figure(part.position.x_mm) +
                          ", " + figure(part.position.y_mm) + ") mm never enters the work volume");
  }
  if (inside->end_s <= now_s) {
    return cell_error(CellErrorCode::kLeavesWorkVolume,
                      "interception: the part left the work volume at t = " +
                          figure(inside->end_s) + " s, now is " + figure(now_s) + " s");
  }
  const double start_s = std::max(now_s, inside->begin_s);
  const double horizon_end_s = now_s + options.horizon_s;
  const double end_s = std::min(inside->end_s, horizon_end_s);
  if (start_s >= end_s) {
    return cell_error(CellErrorCode::kNoReachableSolution,
                      "interception: the part enters the work volume at t = " + figure(start_s) +
                          " s, after the horizon of " + figure(options.horizon_s) + " s");
  }
  const double step_s = std::max(options.scan_step_s, (end_s - start_s) / kMaxScanSamples);

  const Evaluator evaluate(part, current, now_s, layout, arm);
  bool any_inside = false;
  bool any_reachable = false;
  double least_slack_s = std::numeric_limits<double>::infinity();
  std::string first_refusal;
  double previous_s = start_s;
  for (std::size_t k = 0;; ++k) {
    double time_s = start_s + static_cast<double>(k) * step_s;
    const bool last = time_s >= end_s;
    if (last) time_s = end_s;
    const Candidate c = evaluate.at(time_s);
    any_inside = any_inside || c.reach != Reach::kOutside;
    if (c.reach == Reach::kUnreachable && first_refusal.empty()) first_refusal = c.refusal;
    if (c.reach == Reach::kLate || c.reach == Reach::kInTime) {
      any_reachable = true;
      least_slack_s = std::min(least_slack_s, c.slack_s);
    }
    if (c.reach == Reach::kInTime) {
      if (k == 0) return result(c, time_s, layout);
      // previous_s was not in time (outside, unreachable or late), time_s is.
      double early_s = previous_s;
      double late_s = time_s;
      Candidate best = c;
      while (late_s - early_s > options.tolerance_s) {
        const double mid_s = 0.5 * (early_s + late_s);
        const Candidate m = evaluate.at(mid_s);
        if (m.reach == Reach::kInTime) {
          late_s = mid_s;
          best = m;
        } else {
          early_s = mid_s;
        }
      }
      return result(best, late_s, layout);
    }
    previous_s = time_s;
    if (last) break;
  }

  const bool cut_by_horizon = horizon_end_s < inside->end_s;
  if (!any_inside) {
    return cell_error(CellErrorCode::kOutsideWorkVolume,
                      "interception: the part is inside the work volume only between t = " +
                          figure(inside->begin_s) + " and " + figure(inside->end_s) +
                          " s, shorter than a scan step of " + figure(step_s) + " s");
  }
  if (any_reachable && !cut_by_horizon) {
    return cell_error(CellErrorCode::kLeavesWorkVolume,
                      "interception: the part leaves the work volume at t = " + figure(end_s) +
                          " s before the arm can get there (at best " + figure(least_slack_s) +
                          " s late)");
  }
  if (any_reachable) {
    return cell_error(CellErrorCode::kNoReachableSolution,
                      "interception: the arm cannot meet the part within the horizon of " +
                          figure(options.horizon_s) + " s (at best " + figure(least_slack_s) +
                          " s late)");
  }
  return cell_error(CellErrorCode::kNoReachableSolution,
                    "interception: no point of the part's path in the work volume between t = " +
                        figure(start_s) + " and " + figure(end_s) +
                        " s is within reach and limits (" + first_refusal + ")");
}

}  // namespace relay::cell

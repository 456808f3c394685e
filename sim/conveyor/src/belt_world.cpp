#include "relay/sim_conveyor/belt_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace relay::sim_conveyor {

BeltWorld::BeltWorld(const ConveyorScenario& scenario)
    : scenario_(validated_scenario(scenario)),
      speed_(scenario_.belt, scenario_.seed),
      arrivals_rng_(stream_seed(scenario_.seed, Stream::kArrivals)),
      min_spacing_mm_(scenario_.parts.size_mm * std::sqrt(2.0) + scenario_.parts.min_gap_mm),
      mean_extra_spacing_mm_(scenario_.parts.mean_interval_s * scenario_.belt.speed_mm_s -
                             min_spacing_mm_),
      lateral_limit_mm_(
          (scenario_.belt.y_max_mm - scenario_.belt.y_min_mm - scenario_.parts.size_mm) / 2.0) {
  for (const PartColour& c : scenario_.parts.colours) colour_weight_total_ += c.weight;
  schedule_next_arrival();
}

void BeltWorld::schedule_next_arrival() {
  // A shifted exponential: the spacing never drops below the minimum, and its mean is exactly
  // mean_interval_s of belt travel at the nominal speed.
  next_arrival_travel_mm_ += min_spacing_mm_ + arrivals_rng_.exponential(mean_extra_spacing_mm_);
}

Part BeltWorld::make_part(double entry_travel_mm, double entered_at_s) {
  const PartSpec& spec = scenario_.parts;
  Part part;
  part.id = next_id_++;
  part.y_mm = (scenario_.belt.y_min_mm + scenario_.belt.y_max_mm) / 2.0 +
              std::clamp(spec.lateral_stddev_mm * arrivals_rng_.normal(), -lateral_limit_mm_,
                         lateral_limit_mm_);
  part.orientation_deg =
      arrivals_rng_.uniform(-spec.orientation_spread_deg, spec.orientation_spread_deg);
  double pick = arrivals_rng_.uniform() * colour_weight_total_;
  part.colour_index = spec.colours.size() - 1;
  for (std::size_t i = 0; i < spec.colours.size(); ++i) {
    if (pick < spec.colours[i].weight) {
      part.colour_index = i;
      break;
    }
    pick -= spec.colours[i].weight;
  }
  part.colour = spec.colours[part.colour_index].bgr;
  part.on_belt = true;
  part.entered_at_s = entered_at_s;
  part.x_mm = scenario_.belt.start_x_mm + (travel_mm_ - entry_travel_mm);
  return part;
}

StepEvents BeltWorld::step(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    throw std::invalid_argument("BeltWorld::step: dt_s must be finite and >= 0, not " +
                                std::to_string(dt_s));
  }
  StepEvents events;
  const double start_s = time_s_;
  const double start_travel_mm = travel_mm_;
  const double travelled_mm = speed_.advance(dt_s);
  time_s_ += dt_s;
  travel_mm_ += travelled_mm;

  for (std::size_t i = 0; i < parts_.size(); ++i) {
    if (parts_[i].on_belt) {
      parts_[i].x_mm = scenario_.belt.start_x_mm + (travel_mm_ - entry_travel_mm_[i]);
    }
  }
  while (next_arrival_travel_mm_ <= travel_mm_) {
    // When within the step the belt passed the arrival mark; the speed is all but constant over
    // a step, so by proportion.
    const double entered_at_s =
        travelled_mm > 0.0
            ? start_s + dt_s * (next_arrival_travel_mm_ - start_travel_mm) / travelled_mm
            : time_s_;
    parts_.push_back(make_part(next_arrival_travel_mm_, entered_at_s));
    entry_travel_mm_.push_back(next_arrival_travel_mm_);
    events.arrived.push_back(parts_.back().id);
    ++arrived_count_;
    schedule_next_arrival();
  }
  for (std::size_t i = parts_.size(); i-- > 0;) {
    if (parts_[i].on_belt && parts_[i].x_mm > scenario_.belt.end_x_mm) {
      events.departed.push_back(parts_[i].id);
      erase_at(i);
      ++departed_count_;
    }
  }
  std::reverse(events.departed.begin(), events.departed.end());
  return events;
}

std::ptrdiff_t BeltWorld::index_of(int id) const {
  const auto it =
      std::find_if(parts_.begin(), parts_.end(), [id](const Part& p) { return p.id == id; });
  return it == parts_.end() ? -1 : it - parts_.begin();
}

void BeltWorld::erase_at(std::size_t index) {
  parts_.erase(parts_.begin() + static_cast<std::ptrdiff_t>(index));
  entry_travel_mm_.erase(entry_travel_mm_.begin() + static_cast<std::ptrdiff_t>(index));
}

std::optional<Part> BeltWorld::find_part(int id) const {
  const std::ptrdiff_t i = index_of(id);
  if (i < 0) return std::nullopt;
  return parts_[static_cast<std::size_t>(i)];
}

std::optional<Part> BeltWorld::part_near(double x_mm, double y_mm, double tolerance_mm) const {
  const Part* nearest = nullptr;
  double nearest_mm = std::numeric_limits<double>::infinity();
  for (const Part& p : parts_) {
    if (!p.on_belt) continue;
    const double d = std::hypot(p.x_mm - x_mm, p.y_mm - y_mm);
    if (d <= tolerance_mm && d < nearest_mm) {
      nearest = &p;
      nearest_mm = d;
    }
  }
  if (nearest == nullptr) return std::nullopt;
  return *nearest;
}

std::optional<Part> BeltWorld::remove_part(int id) {
  const std::ptrdiff_t i = index_of(id);
  if (i < 0) return std::nullopt;
  Part part = parts_[static_cast<std::size_t>(i)];
  erase_at(static_cast<std::size_t>(i));
  ++removed_count_;
  return part;
}

bool BeltWorld::lift_part(int id) {
  const std::ptrdiff_t i = index_of(id);
  if (i < 0) return false;
  parts_[static_cast<std::size_t>(i)].on_belt = false;
  entry_travel_mm_[static_cast<std::size_t>(i)] = std::numeric_limits<double>::quiet_NaN();
  return true;
}

bool BeltWorld::move_lifted_part(int id, double x_mm, double y_mm, double orientation_deg) {
  const std::ptrdiff_t i = index_of(id);
  if (i < 0 || parts_[static_cast<std::size_t>(i)].on_belt) return false;
  if (!std::isfinite(x_mm) || !std::isfinite(y_mm) || !std::isfinite(orientation_deg)) {
    throw std::invalid_argument("BeltWorld::move_lifted_part: position must be finite");
  }
  Part& part = parts_[static_cast<std::size_t>(i)];
  part.x_mm = x_mm;
  part.y_mm = y_mm;
  part.orientation_deg = orientation_deg;
  return true;
}

}  // namespace relay::sim_conveyor

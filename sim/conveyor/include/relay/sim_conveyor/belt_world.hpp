#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "relay/sim_conveyor/belt_speed.hpp"
#include "relay/sim_conveyor/conveyor_scenario.hpp"
#include "relay/sim_conveyor/rng.hpp"

namespace relay::sim_conveyor {

// One part's ground truth: its footprint's centre in the cell plane and its orientation, the
// angle from +x towards +y of one of its sides (so +-45 degrees cover every square), positive
// turning +u towards +v in the image.
struct Part {
  int id = 0;  // 1, 2, ... in order of arrival
  double x_mm = 0.0;
  double y_mm = 0.0;
  double orientation_deg = 0.0;
  std::size_t colour_index = 0;  // into the scenario's parts.colours
  Bgr colour;
  // False once lifted off the belt (lift_part): it no longer moves with the belt.
  bool on_belt = true;
  double entered_at_s = 0.0;  // when the belt took it on at start_x_mm
};

// What a step changed besides positions: ids that came onto the belt at its upstream end, and
// ids that fell off its downstream end (missed by the arm) and are gone from parts().
struct StepEvents {
  std::vector<int> arrived;
  std::vector<int> departed;
};

// The belt and its parts. Time only moves when step() is called, so the caller owns the clock.
// Everything random comes from the scenario's seed: the same seed and the same steps give the
// same parts, and the belt's motion does not even depend on the steps (see BeltSpeed).
class BeltWorld {
 public:
  // Throws ScenarioError for a scenario that fails validate().
  explicit BeltWorld(const ConveyorScenario& scenario);

  // Throws std::invalid_argument for a negative or non-finite dt_s. Costs one iteration per
  // 10 ms of dt_s.
  StepEvents step(double dt_s);

  const ConveyorScenario& scenario() const { return scenario_; }
  double time_s() const { return time_s_; }
  // The true instantaneous speed (with its jitter) and the distance run since the start.
  double belt_speed_mm_s() const { return speed_.speed_mm_s(); }
  double belt_travel_mm() const { return travel_mm_; }

  // Parts on the belt and parts lifted off it, in order of arrival.
  const std::vector<Part>& parts() const { return parts_; }
  std::optional<Part> find_part(int id) const;

  // The on-belt part nearest to (x_mm, y_mm) if its centre is within tolerance_mm: "would a
  // gripper closing here now get a part".
  std::optional<Part> part_near(double x_mm, double y_mm, double tolerance_mm) const;
  // Takes a part out of the world (picked, dropped in the bin); nullopt for an unknown id.
  std::optional<Part> remove_part(int id);
  // Takes a part off the belt but keeps it in the world (held by the gripper, still seen by the
  // camera); false for an unknown id.
  bool lift_part(int id);
  // Moves a lifted part; false when `id` is unknown or on the belt.
  bool move_lifted_part(int id, double x_mm, double y_mm, double orientation_deg);

  std::size_t arrived_count() const { return arrived_count_; }
  std::size_t removed_count() const { return removed_count_; }
  std::size_t departed_count() const { return departed_count_; }

 private:
  void schedule_next_arrival();
  Part make_part(double entry_travel_mm, double entered_at_s);
  std::ptrdiff_t index_of(int id) const;  // -1 when unknown
  void erase_at(std::size_t index);

  ConveyorScenario scenario_;
  BeltSpeed speed_;
  Rng arrivals_rng_;
  double min_spacing_mm_;
  double mean_extra_spacing_mm_;
  double lateral_limit_mm_;
  double colour_weight_total_ = 0.0;
  double time_s_ = 0.0;
  double travel_mm_ = 0.0;
  double next_arrival_travel_mm_ = 0.0;
  int next_id_ = 1;
  std::vector<Part> parts_;
  // Beside parts_, index for index: the belt's travel when the part came on (NaN once lifted),
  // so a riding part's x is computed from the travel instead of summed step by step.
  std::vector<double> entry_travel_mm_;
  std::size_t arrived_count_ = 0;
  std::size_t removed_count_ = 0;
  std::size_t departed_count_ = 0;
};

}  // namespace relay::sim_conveyor

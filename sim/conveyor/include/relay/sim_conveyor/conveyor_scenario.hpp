#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "relay/cli/cli.hpp"
#include "relay/sim_conveyor/cell_layout.hpp"

namespace relay::sim_conveyor {

// A conveyor scenario that cannot be used. `key()` is the JSON path of the offending value
// ("belt.jitter.limit_fraction", "parts.colours[2].bgr"), empty when the text as a whole is at
// fault. A usage error: an executable given a bad scenario exits 2.
class ScenarioError : public cli::UsageError {
 public:
  ScenarioError(std::string key, const std::string& problem);
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

struct Bgr {
  std::uint8_t b = 0;
  std::uint8_t g = 0;
  std::uint8_t r = 0;
  friend bool operator==(const Bgr&, const Bgr&) = default;
};

// The belt's speed wanders as a mean-reverting random walk (Ornstein-Uhlenbeck) of the fraction
// by which it is off the nominal speed, clipped to +-limit_fraction, so it averages to the
// nominal speed over anything much longer than time_constant_s.
struct BeltJitter {
  double stddev_fraction = 0.02;
  double limit_fraction = 0.05;
  double time_constant_s = 4.0;
  friend bool operator==(const BeltJitter&, const BeltJitter&) = default;
};

struct BeltSpec {
  double speed_mm_s = 16.99;  // the paper's measured belt speed
  BeltJitter jitter;
  // The band the belt occupies across the image (y in mm). The paper's parts ran at v = 120 px at
  // 640x480 (y = 88 mm), but its bin D(500, 90) px would then sit on the belt; the band is moved
  // down so that a 40 x 30 mm bin centred on D clears the belt's far rail: 36 mm of belt, its
  // centre at y = 103 mm (v = 140 px at 640x480), inside all three views.
  double y_min_mm = 85.0;
  double y_max_mm = 121.0;
  // Parts are put on at start_x_mm and fall off at end_x_mm (centres), both outside the view so
  // parts slide in and out of the picture.
  double start_x_mm = -30.0;
  double end_x_mm = 500.0;
  // The belt's loop length: its texture repeats after this much travel.
  double loop_length_mm = 1500.0;
  Bgr colour{64, 66, 68};
  double texture_contrast_grey = 6.0;  // standard deviation of the belt's mottling and grain
  double seam_contrast_grey = 10.0;    // the belt's joint, once per loop; 0 for none
  friend bool operator==(const BeltSpec&, const BeltSpec&) = default;
};

struct PartColour {
  std::string name;
  Bgr bgr;
  double weight = 1.0;  // relative frequency among the parts
  friend bool operator==(const PartColour&, const PartColour&) = default;
};

// Red, green, blue, yellow and "belt grey", a colour 14 grey levels off the belt's.
std::vector<PartColour> default_part_colours();

// Parts arrive on the belt at random: the belt travel between two arrivals is the minimum
// spacing plus an exponential remainder, so the mean interval is mean_interval_s at the nominal
// speed and no two parts are ever closer than their diagonal plus min_gap_mm.
struct PartSpec {
  double size_mm = 20.0;  // the paper's 20 x 20 x 5 mm parts, seen from above
  double mean_interval_s = 8.0;
  double min_gap_mm = 20.0;        // between the circles round two neighbours' footprints
  double lateral_stddev_mm = 2.0;  // around the belt's centre line, clipped to keep parts on it
  double orientation_spread_deg = 20.0;  // orientations uniform in +-spread, at most 45
  std::vector<PartColour> colours = default_part_colours();
  friend bool operator==(const PartSpec&, const PartSpec&) = default;
};

// The light as a gain on the scene's reflectance plus an offset: a slow sinusoidal drift of
// both, a lamp that switches on and off at random (exponential intervals, mean
// step_mean_interval_s; 0 switches it never), a per-frame flicker, and a fixed vignetting.
struct LightSpec {
  double drift_fraction = 0.05;
  double drift_period_s = 90.0;
  double offset_grey = 3.0;
  double offset_period_s = 150.0;
  double step_mean_interval_s = 120.0;
  double step_fraction = 0.10;  // the lamp's share of the light when on
  double flicker_fraction = 0.003;
  double vignetting_fraction = 0.12;  // darkening in the corners
  friend bool operator==(const LightSpec&, const LightSpec&) = default;
};

struct CameraSpec {
  int width_px = 640;
  int height_px = 480;
  double noise_stddev_grey = 2.0;  // Gaussian, per pixel and channel
  friend bool operator==(const CameraSpec&, const CameraSpec&) = default;
};

// What does not move: the table, the belt's side rails, the target bin and the robot's base (the
// arm itself moves and is not drawn here).
struct SurroundSpec {
  Bgr table_colour{150, 160, 172};
  Bgr rail_colour{184, 182, 180};
  double rail_width_mm = 3.0;
  Bgr bin_colour{40, 120, 50};
  PointMm bin_centre_mm = to_mm(kTargetBinD640, 640);
  double bin_length_mm = 40.0;  // along x
  double bin_width_mm = 30.0;   // along y
  Bgr base_colour{45, 45, 48};
  PointMm base_centre_mm = to_mm(kRobotBaseA640, 640);
  double base_radius_mm = 30.0;
  friend bool operator==(const SurroundSpec&, const SurroundSpec&) = default;
};

struct ConveyorScenario {
  std::string name = "paper_cell";
  std::uint64_t seed = 1;
  BeltSpec belt;
  PartSpec parts;
  LightSpec light;
  CameraSpec camera;
  SurroundSpec surround;
  friend bool operator==(const ConveyorScenario&, const ConveyorScenario&) = default;
};

// Throws ScenarioError naming the first field that is out of range or not finite, or that
// contradicts another: a belt narrower than a part, arrivals so frequent that the minimum
// spacing could not be kept, a belt band outside the view, a bin on the belt.
void validate(const ConveyorScenario& scenario);
// validate(), then the scenario itself: for the member initialisers of what is built from one.
const ConveyorScenario& validated_scenario(const ConveyorScenario& scenario);

// Every key is optional (the defaults are the paper's cell) but unknown keys, wrong types and
// bad values are ScenarioErrors naming their key; the result has passed validate().
ConveyorScenario parse_scenario(const nlohmann::json& document);
// The scenario in `text` (`source` names it in messages), parsed strictly: a duplicate key or a
// number beyond a double is a ScenarioError naming its key, malformed JSON one with key "".
ConveyorScenario parse_scenario_text(std::string_view text, const std::string& source);
// Throws ScenarioError (key "") when the file cannot be read.
ConveyorScenario load_scenario(const std::filesystem::path& path);

}  // namespace relay::sim_conveyor

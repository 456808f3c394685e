#include "relay/sim_conveyor/conveyor_scenario.hpp"

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <nlohmann/json.hpp>

#include "relay/cli/input_file.hpp"
#include "relay/cli/strict_json.hpp"
#include "relay/cli/terminal_text.hpp"

namespace relay::sim_conveyor {

using nlohmann::json;

ScenarioError::ScenarioError(std::string key, const std::string& problem)
    // The key may be any string of the file: escaped, so the message stays one line.
    : cli::UsageError(key.empty() ? problem : cli::escape_for_terminal(key) + ": " + problem),
      key_(std::move(key)) {}

std::vector<PartColour> default_part_colours() {
  return {
      {"red", {40, 40, 200}, 1.0},
      {"green", {60, 170, 60}, 1.0},
      {"blue", {190, 90, 40}, 1.0},
      {"yellow", {50, 190, 210}, 1.0},
      // Close to the belt's (64, 66, 68): the part a plain colour threshold cannot find.
      {"belt_grey", {78, 80, 84}, 1.0},
  };
}

namespace {

std::string show(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// ---- validation -------------------------------------------------------------------------------

void finite(double v, const std::string& key) {
  if (!std::isfinite(v)) throw ScenarioError(key, "must be a finite number");
}

// A value in [lo, hi]; `lo_open` makes it (lo, hi].
void in_range(double v, const std::string& key, double lo, double hi, bool lo_open = false) {
  finite(v, key);
  if (lo_open ? v <= lo : v < lo) {
    throw ScenarioError(key, show(v) + " must be " + (lo_open ? "> " : ">= ") + show(lo));
  }
  if (v > hi) throw ScenarioError(key, show(v) + " must be <= " + show(hi));
}

void validate_belt(const ConveyorScenario& s) {
  const BeltSpec& b = s.belt;
  in_range(b.speed_mm_s, "belt.speed_mm_s", 0.0, 1000.0, true);
  in_range(b.jitter.stddev_fraction, "belt.jitter.stddev_fraction", 0.0, 0.5);
  in_range(b.jitter.limit_fraction, "belt.jitter.limit_fraction", 0.0, 0.5);
  in_range(b.jitter.time_constant_s, "belt.jitter.time_constant_s", 0.0, 3600.0, true);
  in_range(b.y_min_mm, "belt.y_min_mm", -1000.0, 1000.0);
  in_range(b.y_max_mm, "belt.y_max_mm", -1000.0, 1000.0);
  if (b.y_max_mm - b.y_min_mm < s.parts.size_mm) {
    throw ScenarioError("belt.y_max_mm", "the belt (y " + show(b.y_min_mm) + ".." +
                                             show(b.y_max_mm) + " mm) is narrower than a part (" +
                                             show(s.parts.size_mm) + " mm)");
  }
  in_range(b.start_x_mm, "belt.start_x_mm", -1000.0, 1000.0);
  in_range(b.end_x_mm, "belt.end_x_mm", -1000.0, 2000.0);
  if (b.end_x_mm <= b.start_x_mm) {
    throw ScenarioError("belt.end_x_mm", show(b.end_x_mm) + " must be beyond belt.start_x_mm (" +
                                             show(b.start_x_mm) + ")");
  }
  in_range(b.loop_length_mm, "belt.loop_length_mm", 100.0, 100000.0);
  in_range(b.texture_contrast_grey, "belt.texture_contrast_grey", 0.0, 50.0);
  in_range(b.seam_contrast_grey, "belt.seam_contrast_grey", 0.0, 100.0);
}

void validate_parts(const ConveyorScenario& s) {
  const PartSpec& p = s.parts;
  in_range(p.size_mm, "parts.size_mm", 0.0, 200.0, true);
  in_range(p.min_gap_mm, "parts.min_gap_mm", 0.0, 10000.0);
  in_range(p.mean_interval_s, "parts.mean_interval_s", 0.0, 1e7, true);
  const double min_spacing_mm = p.size_mm * std::sqrt(2.0) + p.min_gap_mm;
  const double mean_spacing_mm = p.mean_interval_s * s.belt.speed_mm_s;
  if (mean_spacing_mm <= min_spacing_mm) {
    throw ScenarioError("parts.mean_interval_s",
                        show(p.mean_interval_s) + " s at " + show(s.belt.speed_mm_s) +
                            " mm/s puts parts " + show(mean_spacing_mm) +
                            " mm apart on average, not more than the minimum spacing " +
                            show(min_spacing_mm) + " mm (size_mm * sqrt 2 + min_gap_mm)");
  }
  in_range(p.lateral_stddev_mm, "parts.lateral_stddev_mm", 0.0, 1000.0);
  in_range(p.orientation_spread_deg, "parts.orientation_spread_deg", 0.0, 45.0);
  if (p.colours.empty()) throw ScenarioError("parts.colours", "must name at least one colour");
  for (std::size_t i = 0; i < p.colours.size(); ++i) {
    const std::string key = "parts.colours[" + std::to_string(i) + "]";
    if (p.colours[i].name.empty()) throw ScenarioError(key + ".name", "must not be empty");
    in_range(p.colours[i].weight, key + ".weight", 0.0, 1e6, true);
  }
}

void validate_light(const LightSpec& l) {
  in_range(l.drift_fraction, "light.drift_fraction", 0.0, 0.5);
  in_range(l.drift_period_s, "light.drift_period_s", 0.0, 1e7, true);
  in_range(l.offset_grey, "light.offset_grey", 0.0, 50.0);
  in_range(l.offset_period_s, "light.offset_period_s", 0.0, 1e7, true);
  in_range(l.step_mean_interval_s, "light.step_mean_interval_s", 0.0, 1e7);
  if (l.step_mean_interval_s > 0.0 && l.step_mean_interval_s < 1.0) {
    throw ScenarioError("light.step_mean_interval_s",
                        show(l.step_mean_interval_s) + " must be 0 (no steps) or >= 1");
  }
  in_range(l.step_fraction, "light.step_fraction", 0.0, 1.0);
  in_range(l.flicker_fraction, "light.flicker_fraction", 0.0, 0.1);
  in_range(l.vignetting_fraction, "light.vignetting_fraction", 0.0, 0.5);
}

void validate_camera_and_surround(const ConveyorScenario& s) {
  const CameraSpec& c = s.camera;
  if (c.width_px < 160 || c.width_px > 1920) {
    throw ScenarioError("camera.width_px", std::to_string(c.width_px) + " must be in 160..1920");
  }
  if (c.height_px < 120 || c.height_px > 1080) {
    throw ScenarioError("camera.height_px", std::to_string(c.height_px) + " must be in 120..1080");
  }
  in_range(c.noise_stddev_grey, "camera.noise_stddev_grey", 0.0, 50.0);

  const SurroundSpec& r = s.surround;
  in_range(r.rail_width_mm, "surround.rail_width_mm", 0.0, 50.0);
  const double view_height_mm = c.height_px / px_per_mm(c.width_px);
  const double belt_top_mm = s.belt.y_min_mm - r.rail_width_mm;
  const double belt_bottom_mm = s.belt.y_max_mm + r.rail_width_mm;
  if (belt_top_mm < 0.0) {
    throw ScenarioError("belt.y_min_mm", "the belt and its rails start at y = " +
                                             show(belt_top_mm) + " mm, above the view");
  }
  if (belt_bottom_mm > view_height_mm) {
    throw ScenarioError("belt.y_max_mm",
                        "the belt and its rails reach y = " + show(belt_bottom_mm) +
                            " mm, below the " + std::to_string(c.width_px) + "x" +
                            std::to_string(c.height_px) + " view (" + show(view_height_mm) +
                            " mm)");
  }
  in_range(r.bin_centre_mm.x_mm, "surround.bin_centre_mm[0]", -1000.0, 1000.0);
  in_range(r.bin_centre_mm.y_mm, "surround.bin_centre_mm[1]", -1000.0, 1000.0);
  in_range(r.bin_length_mm, "surround.bin_length_mm", 0.0, 1000.0, true);
  in_range(r.bin_width_mm, "surround.bin_width_mm", 0.0, 1000.0, true);
  const double bin_top = r.bin_centre_mm.y_mm - r.bin_width_mm / 2.0;
  const double bin_bottom = r.bin_centre_mm.y_mm + r.bin_width_mm / 2.0;
  if (bin_bottom > belt_top_mm && bin_top < belt_bottom_mm) {
    throw ScenarioError("surround.bin_centre_mm",
                        "the bin (y " + show(bin_top) + ".." + show(bin_bottom) +
                            " mm) overlaps the belt and its rails (y " + show(belt_top_mm) + ".." +
                            show(belt_bottom_mm) + " mm)");
  }
  in_range(r.base_centre_mm.x_mm, "surround.base_centre_mm[0]", -1000.0, 1000.0);
  in_range(r.base_centre_mm.y_mm, "surround.base_centre_mm[1]", -1000.0, 1000.0);
  in_range(r.base_radius_mm, "surround.base_radius_mm", 0.0, 1000.0, true);
  // The base is drawn on a square plate 2.8 radii wide.
  const double plate_top = r.base_centre_mm.y_mm - 1.4 * r.base_radius_mm;
  const double plate_bottom = r.base_centre_mm.y_mm + 1.4 * r.base_radius_mm;
  if (plate_bottom > belt_top_mm && plate_top < belt_bottom_mm) {
    throw ScenarioError("surround.base_centre_mm",
                        "the robot's base plate (y " + show(plate_top) + ".." + show(plate_bottom) +
                            " mm) overlaps the belt and its rails (y " + show(belt_top_mm) + ".." +
                            show(belt_bottom_mm) + " mm)");
  }
}

// ---- parsing ----------------------------------------------------------------------------------

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

// One JSON object of the scenario: rejects keys it does not know, so a typo is an error naming
// it instead of a default silently kept, and reads typed values into the struct.
class Section {
 public:
  Section(const json& object, std::string path, std::initializer_list<const char*> allowed)
      : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) throw ScenarioError(path_, "must be an object");
    for (const auto& [key, value] : object_.items()) {
      bool known = false;
      for (const char* name : allowed) known = known || key == name;
      if (!known) throw ScenarioError(join(path_, key), "unknown key");
    }
  }

  const json* find(const char* key) const {
    const auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }
  std::string key(const char* name) const { return join(path_, name); }

  void number(const char* name, double& out) const {
    if (const json* v = find(name)) out = as_number(*v, key(name));
  }
  void integer(const char* name, int& out) const {
    const json* v = find(name);
    if (v == nullptr) return;
    // nlohmann keeps integers above INT64_MAX as unsigned: range-check those before converting.
    const bool fits = v->is_number_unsigned()
                          ? v->get<std::uint64_t>() <= std::uint64_t{1} << 30
                          : v->is_number_integer() && v->get<std::int64_t>() >= -(1LL << 30) &&
                                v->get<std::int64_t>() <= 1LL << 30;
    if (!v->is_number_integer()) throw ScenarioError(key(name), "must be an integer");
    if (!fits) throw ScenarioError(key(name), v->dump() + " is out of range");
    out = static_cast<int>(v->get<std::int64_t>());
  }
  void text(const char* name, std::string& out) const {
    const json* v = find(name);
    if (v == nullptr) return;
    if (!v->is_string()) throw ScenarioError(key(name), "must be a string");
    out = v->get<std::string>();
  }
  void colour(const char* name, Bgr& out) const {
    if (const json* v = find(name)) out = as_bgr(*v, key(name));
  }
  void point(const char* name, PointMm& out) const {
    const json* v = find(name);
    if (v == nullptr) return;
    if (!v->is_array() || v->size() != 2) {
      throw ScenarioError(key(name), "must be an array [x_mm, y_mm]");
    }
    out = {as_number((*v)[0], key(name) + "[0]"), as_number((*v)[1], key(name) + "[1]")};
  }

  static double as_number(const json& v, const std::string& key) {
    if (!v.is_number()) throw ScenarioError(key, "must be a number");
    const double x = v.get<double>();
    finite(x, key);
    return x;
  }
  static Bgr as_bgr(const json& v, const std::string& key) {
    const auto channel = [&](std::size_t i) {
      const json& c = v[i];
      if (!c.is_number_integer() || c.get<std::int64_t>() < 0 || c.get<std::int64_t>() > 255) {
        throw ScenarioError(key + "[" + std::to_string(i) + "]", "must be an integer in 0..255");
      }
      return static_cast<std::uint8_t>(c.get<std::int64_t>());
    };
    if (!v.is_array() || v.size() != 3) throw ScenarioError(key, "must be an array [b, g, r]");
    return {channel(0), channel(1), channel(2)};
  }

 private:
  const json& object_;
  std::string path_;
};

void parse_belt(const json& object, BeltSpec& b) {
  const Section s(object, "belt",
                  {"speed_mm_s", "jitter", "y_min_mm", "y_max_mm", "start_x_mm", "end_x_mm",
                   "loop_length_mm", "colour_bgr", "texture_contrast_grey", "seam_contrast_grey"});
  s.number("speed_mm_s", b.speed_mm_s);
  if (const json* j = s.find("jitter")) {
    const Section js(*j, "belt.jitter", {"stddev_fraction", "limit_fraction", "time_constant_s"});
    js.number("stddev_fraction", b.jitter.stddev_fraction);
    js.number("limit_fraction", b.jitter.limit_fraction);
    js.number("time_constant_s", b.jitter.time_constant_s);
  }
  s.number("y_min_mm", b.y_min_mm);
  s.number("y_max_mm", b.y_max_mm);
  s.number("start_x_mm", b.start_x_mm);
  s.number("end_x_mm", b.end_x_mm);
  s.number("loop_length_mm", b.loop_length_mm);
  s.colour("colour_bgr", b.colour);
  s.number("texture_contrast_grey", b.texture_contrast_grey);
  s.number("seam_contrast_grey", b.seam_contrast_grey);
}

void parse_parts(const json& object, PartSpec& p) {
  const Section s(object, "parts",
                  {"size_mm", "mean_interval_s", "min_gap_mm", "lateral_stddev_mm",
                   "orientation_spread_deg", "colours"});
  s.number("size_mm", p.size_mm);
  s.number("mean_interval_s", p.mean_interval_s);
  s.number("min_gap_mm", p.min_gap_mm);
  s.number("lateral_stddev_mm", p.lateral_stddev_mm);
  s.number("orientation_spread_deg", p.orientation_spread_deg);
  if (const json* list = s.find("colours")) {
    if (!list->is_array()) throw ScenarioError("parts.colours", "must be an array");
    p.colours.clear();
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string path = "parts.colours[" + std::to_string(i) + "]";
      const Section c((*list)[i], path, {"name", "bgr", "weight"});
      PartColour colour;
      if (c.find("name") == nullptr) throw ScenarioError(c.key("name"), "required key is missing");
      if (c.find("bgr") == nullptr) throw ScenarioError(c.key("bgr"), "required key is missing");
      c.text("name", colour.name);
      c.colour("bgr", colour.bgr);
      c.number("weight", colour.weight);
      p.colours.push_back(std::move(colour));
    }
  }
}

void parse_light(const json& object, LightSpec& l) {
  const Section s(
      object, "light",
      {"drift_fraction", "drift_period_s", "offset_grey", "offset_period_s", "step_mean_interval_s",
       "step_fraction", "flicker_fraction", "vignetting_fraction"});
  s.number("drift_fraction", l.drift_fraction);
  s.number("drift_period_s", l.drift_period_s);
  s.number("offset_grey", l.offset_grey);
  s.number("offset_period_s", l.offset_period_s);
  s.number("step_mean_interval_s", l.step_mean_interval_s);
  s.number("step_fraction", l.step_fraction);
  s.number("flicker_fraction", l.flicker_fraction);
  s.number("vignetting_fraction", l.vignetting_fraction);
}

void parse_camera(const json& object, CameraSpec& c) {
  const Section s(object, "camera", {"width_px", "height_px", "noise_stddev_grey"});
  s.integer("width_px", c.width_px);
  s.integer("height_px", c.height_px);
  s.number("noise_stddev_grey", c.noise_stddev_grey);
}

void parse_surround(const json& object, SurroundSpec& r) {
  const Section s(
      object, "surround",
      {"table_bgr", "rail_bgr", "rail_width_mm", "bin_bgr", "bin_centre_mm", "bin_length_mm",
       "bin_width_mm", "base_bgr", "base_centre_mm", "base_radius_mm"});
  s.colour("table_bgr", r.table_colour);
  s.colour("rail_bgr", r.rail_colour);
  s.number("rail_width_mm", r.rail_width_mm);
  s.colour("bin_bgr", r.bin_colour);
  s.point("bin_centre_mm", r.bin_centre_mm);
  s.number("bin_length_mm", r.bin_length_mm);
  s.number("bin_width_mm", r.bin_width_mm);
  s.colour("base_bgr", r.base_colour);
  s.point("base_centre_mm", r.base_centre_mm);
  s.number("base_radius_mm", r.base_radius_mm);
}

}  // namespace

const ConveyorScenario& validated_scenario(const ConveyorScenario& scenario) {
  validate(scenario);
  return scenario;
}

void validate(const ConveyorScenario& scenario) {
  validate_belt(scenario);
  validate_parts(scenario);
  validate_light(scenario.light);
  validate_camera_and_surround(scenario);
}

ConveyorScenario parse_scenario(const json& document) {
  const Section top(document, "", {"name", "seed", "belt", "parts", "light", "camera", "surround"});
  ConveyorScenario scenario;
  top.text("name", scenario.name);
  if (const json* v = top.find("seed")) {
    const bool non_negative =
        v->is_number_unsigned() || (v->is_number_integer() && v->get<std::int64_t>() >= 0);
    if (!non_negative) throw ScenarioError("seed", "must be a non-negative integer");
    scenario.seed = v->get<std::uint64_t>();
  }
  if (const json* v = top.find("belt")) parse_belt(*v, scenario.belt);
  if (const json* v = top.find("parts")) parse_parts(*v, scenario.parts);
  if (const json* v = top.find("light")) parse_light(*v, scenario.light);
  if (const json* v = top.find("camera")) parse_camera(*v, scenario.camera);
  if (const json* v = top.find("surround")) parse_surround(*v, scenario.surround);
  validate(scenario);
  return scenario;
}

ConveyorScenario parse_scenario_text(std::string_view text, const std::string& source) {
  json document;
  try {
    document = cli::parse_strict_json(text, source);
  } catch (const cli::JsonTextError& e) {
    if (e.key().empty()) throw ScenarioError("", e.what());
    throw ScenarioError(e.key(), e.problem() + " (" + source + ")");
  }
  return parse_scenario(document);
}

ConveyorScenario load_scenario(const std::filesystem::path& path) {
  std::string text;
  try {
    text = cli::read_input_file(path, "scenario file");
  } catch (const cli::UsageError& e) {
    throw ScenarioError("", e.what());
  }
  return parse_scenario_text(text, "conveyor scenario '" + path.string() + "'");
}

}  // namespace relay::sim_conveyor

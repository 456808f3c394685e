#include "relay/sim_world/scenario.hpp"

#include <cmath>
#include <initializer_list>
#include <nlohmann/json.hpp>

#include "relay/cli/input_file.hpp"
#include "relay/cli/strict_json.hpp"
#include "relay/cli/terminal_text.hpp"

namespace relay::sim_world {

using nlohmann::json;

ScenarioError::ScenarioError(std::string key, const std::string& problem)
    // The key may be any string of the file: escaped, so the message stays one line.
    : cli::UsageError(key.empty() ? problem : cli::escape_for_terminal(key) + ": " + problem),
      key_(std::move(key)) {}

namespace {

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string index(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

// Rejects keys the scenario format does not know: a typo must not silently become a default.
void allow_only(const json& object, const std::string& path,
                std::initializer_list<const char*> allowed) {
  if (!object.is_object()) throw ScenarioError(path, "must be an object");
  for (const auto& [key, value] : object.items()) {
    bool known = false;
    for (const char* name : allowed) known = known || key == name;
    if (!known) throw ScenarioError(join(path, key), "unknown key");
  }
}

const json* find(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

const json& require(const json& object, const std::string& path, const char* key) {
  const json* value = find(object, key);
  if (value == nullptr) throw ScenarioError(join(path, key), "required key is missing");
  return *value;
}

double number(const json& value, const std::string& path) {
  if (!value.is_number()) throw ScenarioError(path, "must be a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw ScenarioError(path, "must be finite");
  return v;
}

double positive(const json& value, const std::string& path) {
  const double v = number(value, path);
  if (v <= 0.0) throw ScenarioError(path, "must be > 0");
  return v;
}

double non_negative(const json& value, const std::string& path) {
  const double v = number(value, path);
  if (v < 0.0) throw ScenarioError(path, "must be >= 0");
  return v;
}

std::uint32_t unsigned_integer(const json& value, const std::string& path) {
  if (!value.is_number_integer() || value.get<std::int64_t>() < 0 ||
      value.get<std::int64_t>() > 0xFFFFFFFFLL) {
    throw ScenarioError(path, "must be a non-negative integer");
  }
  return static_cast<std::uint32_t>(value.get<std::int64_t>());
}

Vec2 point(const json& value, const std::string& path) {
  if (!value.is_array() || value.size() != 2) {
    throw ScenarioError(path, "must be an array [x, y] in metres");
  }
  return {number(value[0], index(path, 0)), number(value[1], index(path, 1))};
}

Pose2D pose(const json& value, const std::string& path) {
  allow_only(value, path, {"x_m", "y_m", "yaw_rad"});
  Pose2D p;
  if (const json* v = find(value, "x_m")) p.x_m = number(*v, join(path, "x_m"));
  if (const json* v = find(value, "y_m")) p.y_m = number(*v, join(path, "y_m"));
  if (const json* v = find(value, "yaw_rad")) p.yaw_rad = number(*v, join(path, "yaw_rad"));
  return p;
}

Motion motion(const json& value, const std::string& path) {
  if (!value.is_object()) throw ScenarioError(path, "must be an object");
  const json& type = require(value, path, "type");
  if (!type.is_string()) throw ScenarioError(join(path, "type"), "must be a string");
  const std::string kind = type.get<std::string>();
  Motion m;
  if (kind == "static") {
    allow_only(value, path, {"type"});
    return m;
  }
  if (kind == "back_and_forth") {
    allow_only(value, path, {"type", "to_m", "speed_mps"});
    m.kind = Motion::Kind::kBackAndForth;
    m.points_m.push_back(point(require(value, path, "to_m"), join(path, "to_m")));
  } else if (kind == "waypoints") {
    allow_only(value, path, {"type", "waypoints_m", "speed_mps", "loop"});
    m.kind = Motion::Kind::kWaypoints;
    const std::string wp_path = join(path, "waypoints_m");
    const json& waypoints = require(value, path, "waypoints_m");
    if (!waypoints.is_array() || waypoints.empty()) {
      throw ScenarioError(wp_path, "must be a non-empty array of [x, y]");
    }
    for (std::size_t i = 0; i < waypoints.size(); ++i) {
      m.points_m.push_back(point(waypoints[i], index(wp_path, i)));
    }
    if (const json* loop = find(value, "loop")) {
      if (!loop->is_boolean()) throw ScenarioError(join(path, "loop"), "must be true or false");
      m.loop = loop->get<bool>();
    }
  } else {
    throw ScenarioError(join(path, "type"), "unknown motion '" + cli::escape_for_terminal(kind) +
                                                "' (static, back_and_forth, waypoints)");
  }
  m.speed_mps = positive(require(value, path, "speed_mps"), join(path, "speed_mps"));
  return m;
}

template <typename Parse>
void each(const json& document, const char* key, Parse&& parse) {
  const json* list = find(document, key);
  if (list == nullptr) return;
  if (!list->is_array()) throw ScenarioError(key, "must be an array");
  for (std::size_t i = 0; i < list->size(); ++i) parse((*list)[i], index(key, i));
}

}  // namespace

Scenario parse_scenario(const json& document) {
  allow_only(document, "", {"name", "robot", "laser", "walls", "boxes", "circles"});
  Scenario scenario;
  if (const json* name = find(document, "name")) {
    if (!name->is_string()) throw ScenarioError("name", "must be a string");
    scenario.name = name->get<std::string>();
  }
  if (const json* robot = find(document, "robot")) {
    allow_only(*robot, "robot", {"start", "length_m", "width_m"});
    if (const json* v = find(*robot, "start")) scenario.robot.start = pose(*v, "robot.start");
    if (const json* v = find(*robot, "length_m")) {
      scenario.robot.length_m = positive(*v, "robot.length_m");
    }
    if (const json* v = find(*robot, "width_m")) {
      scenario.robot.width_m = positive(*v, "robot.width_m");
    }
  }
  if (const json* laser = find(document, "laser")) {
    allow_only(*laser, "laser",
               {"mount", "noise_stddev_mm", "noise_limit_mm", "seed", "max_range_mm",
                "min_range_mm", "no_return_code"});
    LaserSpec& l = scenario.laser;
    if (const json* v = find(*laser, "mount")) l.mount = pose(*v, "laser.mount");
    if (const json* v = find(*laser, "noise_stddev_mm")) {
      l.noise_stddev_mm = non_negative(*v, "laser.noise_stddev_mm");
    }
    if (const json* v = find(*laser, "noise_limit_mm")) {
      l.noise_limit_mm = non_negative(*v, "laser.noise_limit_mm");
    }
    if (const json* v = find(*laser, "seed")) l.seed = unsigned_integer(*v, "laser.seed");
    if (const json* v = find(*laser, "max_range_mm")) {
      l.max_range_mm = unsigned_integer(*v, "laser.max_range_mm");
      if (l.max_range_mm == 0 || l.max_range_mm > 262143) {
        throw ScenarioError("laser.max_range_mm", "must be in 1..262143 (3-character encoding)");
      }
    }
    if (const json* v = find(*laser, "min_range_mm")) {
      l.min_range_mm = unsigned_integer(*v, "laser.min_range_mm");
    }
    if (const json* v = find(*laser, "no_return_code")) {
      l.no_return_code = unsigned_integer(*v, "laser.no_return_code");
      if (l.no_return_code >= 20) {
        throw ScenarioError("laser.no_return_code", "must be below 20 (a SCIP error code)");
      }
    }
    if (l.min_range_mm >= l.max_range_mm) {
      throw ScenarioError("laser.min_range_mm", "must be below laser.max_range_mm");
    }
  }
  each(document, "walls", [&](const json& item, const std::string& path) {
    allow_only(item, path, {"from_m", "to_m"});
    Wall wall{point(require(item, path, "from_m"), join(path, "from_m")),
              point(require(item, path, "to_m"), join(path, "to_m"))};
    if (wall.from_m == wall.to_m) throw ScenarioError(path, "wall has zero length");
    scenario.walls.push_back(wall);
  });
  each(document, "boxes", [&](const json& item, const std::string& path) {
    allow_only(item, path, {"center_m", "yaw_rad", "length_m", "width_m", "motion"});
    Box box;
    const Vec2 c = point(require(item, path, "center_m"), join(path, "center_m"));
    box.pose = {c.x, c.y, 0.0};
    if (const json* v = find(item, "yaw_rad")) box.pose.yaw_rad = number(*v, join(path, "yaw_rad"));
    box.length_m = positive(require(item, path, "length_m"), join(path, "length_m"));
    box.width_m = positive(require(item, path, "width_m"), join(path, "width_m"));
    if (const json* v = find(item, "motion")) box.motion = motion(*v, join(path, "motion"));
    scenario.boxes.push_back(box);
  });
  each(document, "circles", [&](const json& item, const std::string& path) {
    allow_only(item, path, {"center_m", "radius_m", "motion"});
    Circle circle;
    circle.center_m = point(require(item, path, "center_m"), join(path, "center_m"));
    circle.radius_m = positive(require(item, path, "radius_m"), join(path, "radius_m"));
    if (const json* v = find(item, "motion")) circle.motion = motion(*v, join(path, "motion"));
    scenario.circles.push_back(circle);
  });
  return scenario;
}

Scenario parse_scenario_text(std::string_view text, const std::string& source) {
  json document;
  try {
    document = cli::parse_strict_json(text, source);
  } catch (const cli::JsonTextError& e) {
    if (e.key().empty()) throw ScenarioError("", e.what());
    throw ScenarioError(e.key(), e.problem() + " (" + source + ")");
  }
  return parse_scenario(document);
}

Scenario load_scenario(const std::filesystem::path& path) {
  std::string text;
  try {
    text = cli::read_input_file(path, "scenario file");
  } catch (const cli::UsageError& e) {
    throw ScenarioError("", e.what());
  }
  return parse_scenario_text(text, "scenario file '" + path.string() + "'");
}

}  // namespace relay::sim_world

#include "relay/sim_conveyor/conveyor_scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace relay::sim_conveyor {
namespace {

// The key the error names, after checking that the message is one line that names it too.
std::string error_key(const std::string& text) {
  try {
    parse_scenario_text(text, "test.json");
  } catch (const ScenarioError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    if (!e.key().empty()) {
      EXPECT_NE(message.find(e.key()), std::string::npos) << message;
    }
    return e.key();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "(accepted)";
}

std::string validate_key(const ConveyorScenario& s) {
  try {
    validate(s);
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(e.key()), std::string::npos) << e.what();
    return e.key();
  }
  return "(valid)";
}

TEST(ConveyorScenario, DefaultsAreThePapersCell) {
  const ConveyorScenario s;
  EXPECT_NO_THROW(validate(s));
  EXPECT_DOUBLE_EQ(s.belt.speed_mm_s, 16.99);
  EXPECT_DOUBLE_EQ(s.parts.size_mm, 20.0);
  EXPECT_EQ(s.camera.width_px, 640);
  EXPECT_EQ(s.camera.height_px, 480);
  EXPECT_EQ(s.parts.colours.size(), 5u);
  // The bin and the base sit on the paper's D(500, 90) and A(356, 336) at 640x480.
  EXPECT_NEAR(s.surround.bin_centre_mm.x_mm * 1.36, 500.0, 1e-9);
  EXPECT_NEAR(s.surround.bin_centre_mm.y_mm * 1.36, 90.0, 1e-9);
  EXPECT_NEAR(s.surround.base_centre_mm.x_mm * 1.36, 356.0, 1e-9);
  EXPECT_NEAR(s.surround.base_centre_mm.y_mm * 1.36, 336.0, 1e-9);
  EXPECT_DOUBLE_EQ(px_per_mm(1280), 2.72);
  EXPECT_DOUBLE_EQ(px_per_mm(320), 0.68);
}

TEST(ConveyorScenario, TheBeltAndTheArmsBaseAreInsideAllThreeViews) {
  for (const auto& [w, h] : {std::pair{320, 240}, std::pair{640, 480}, std::pair{1280, 720}}) {
    ConveyorScenario s;
    s.camera.width_px = w;
    s.camera.height_px = h;
    EXPECT_NO_THROW(validate(s)) << w << "x" << h;
    const double view_h_mm = h / px_per_mm(w);
    EXPECT_LT(s.belt.y_max_mm + s.surround.rail_width_mm, view_h_mm);
    EXPECT_LT(s.surround.base_centre_mm.y_mm, view_h_mm);
  }
}

TEST(ConveyorScenario, TheShippedFileIsTheDefaults) {
  ConveyorScenario file =
      load_scenario(std::string(RELAY_SIM_CONVEYOR_SCENARIO_DIR) + "/paper_cell.json");
  const ConveyorScenario defaults;
  // The file gives the bin's and base's centres to the micrometre.
  EXPECT_NEAR(file.surround.bin_centre_mm.x_mm, defaults.surround.bin_centre_mm.x_mm, 1e-3);
  EXPECT_NEAR(file.surround.bin_centre_mm.y_mm, defaults.surround.bin_centre_mm.y_mm, 1e-3);
  EXPECT_NEAR(file.surround.base_centre_mm.x_mm, defaults.surround.base_centre_mm.x_mm, 1e-3);
  EXPECT_NEAR(file.surround.base_centre_mm.y_mm, defaults.surround.base_centre_mm.y_mm, 1e-3);
  file.surround.bin_centre_mm = defaults.surround.bin_centre_mm;
  file.surround.base_centre_mm = defaults.surround.base_centre_mm;
  EXPECT_EQ(file, defaults);
}

TEST(ConveyorScenario, ReadsEveryKey) {
  const ConveyorScenario s = parse_scenario_text(R"({
    "name": "fast", "seed": 18446744073709551615,
    "belt": {"speed_mm_s": 30, "jitter": {"stddev_fraction": 0.01, "limit_fraction": 0.03,
             "time_constant_s": 2}, "y_min_mm": 80, "y_max_mm": 130, "start_x_mm": -40,
             "end_x_mm": 520, "loop_length_mm": 900, "colour_bgr": [10, 20, 30],
             "texture_contrast_grey": 4, "seam_contrast_grey": 0},
    "parts": {"size_mm": 25, "mean_interval_s": 5, "min_gap_mm": 5, "lateral_stddev_mm": 1,
              "orientation_spread_deg": 45,
              "colours": [{"name": "white", "bgr": [250, 250, 250]}]},
    "light": {"drift_fraction": 0.1, "drift_period_s": 60, "offset_grey": 0,
              "offset_period_s": 10, "step_mean_interval_s": 0, "step_fraction": 0.5,
              "flicker_fraction": 0, "vignetting_fraction": 0},
    "camera": {"width_px": 1280, "height_px": 720, "noise_stddev_grey": 0},
    "surround": {"table_bgr": [1, 2, 3], "rail_bgr": [4, 5, 6], "rail_width_mm": 2,
                 "bin_bgr": [7, 8, 9], "bin_centre_mm": [400, 40], "bin_length_mm": 50,
                 "bin_width_mm": 40, "base_bgr": [10, 11, 12], "base_centre_mm": [250, 230],
                 "base_radius_mm": 20}
  })",
                                                 "test");
  EXPECT_EQ(s.name, "fast");
  EXPECT_EQ(s.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_DOUBLE_EQ(s.belt.speed_mm_s, 30.0);
  EXPECT_DOUBLE_EQ(s.belt.jitter.time_constant_s, 2.0);
  EXPECT_EQ(s.belt.colour, (Bgr{10, 20, 30}));
  EXPECT_DOUBLE_EQ(s.parts.orientation_spread_deg, 45.0);
  ASSERT_EQ(s.parts.colours.size(), 1u);
  EXPECT_EQ(s.parts.colours[0].name, "white");
  EXPECT_DOUBLE_EQ(s.parts.colours[0].weight, 1.0);
  EXPECT_DOUBLE_EQ(s.light.step_mean_interval_s, 0.0);
  EXPECT_EQ(s.camera.width_px, 1280);
  EXPECT_DOUBLE_EQ(s.surround.bin_centre_mm.y_mm, 40.0);
  EXPECT_DOUBLE_EQ(s.surround.base_radius_mm, 20.0);
}

TEST(ConveyorScenario, UnknownKeysAreNamed) {
  EXPECT_EQ(error_key(R"({"speed_mm_s": 10})"), "speed_mm_s");
  EXPECT_EQ(error_key(R"({"belt": {"jiter": {}}})"), "belt.jiter");
  EXPECT_EQ(error_key(R"({"belt": {"jitter": {"stddev": 0.1}}})"), "belt.jitter.stddev");
  EXPECT_EQ(error_key(R"({"parts": {"colours": [{"name": "a", "bgr": [1, 2, 3], "hue": 1}]}})"),
            "parts.colours[0].hue");
  EXPECT_EQ(error_key(R"({"camera": {"fps": 30}})"), "camera.fps");
}

TEST(ConveyorScenario, NegativeOrZeroSpeedIsRefused) {
  EXPECT_EQ(error_key(R"({"belt": {"speed_mm_s": -16.99}})"), "belt.speed_mm_s");
  EXPECT_EQ(error_key(R"({"belt": {"speed_mm_s": 0}})"), "belt.speed_mm_s");
}

TEST(ConveyorScenario, NonFiniteNumbersAreRefused) {
  // In text, a number beyond a double is the only way to write one.
  EXPECT_EQ(error_key(R"({"belt": {"speed_mm_s": 1e400}})"), "belt.speed_mm_s");
  EXPECT_EQ(error_key(R"({"light": {"drift_fraction": -1e999}})"), "light.drift_fraction");
  // A document built in code, and a struct filled in code, can hold NaN and infinity.
  nlohmann::json doc = {{"parts", {{"lateral_stddev_mm", std::nan("")}}}};
  try {
    parse_scenario(doc);
    ADD_FAILURE() << "NaN accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "parts.lateral_stddev_mm");
  }
  ConveyorScenario s;
  s.belt.jitter.stddev_fraction = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate_key(s), "belt.jitter.stddev_fraction");
  s = ConveyorScenario{};
  s.surround.bin_centre_mm.x_mm = std::nan("");
  EXPECT_EQ(validate_key(s), "surround.bin_centre_mm[0]");
  s = ConveyorScenario{};
  s.camera.noise_stddev_grey = std::nan("");
  EXPECT_EQ(validate_key(s), "camera.noise_stddev_grey");
}

TEST(ConveyorScenario, SpacingThatWouldLetPartsOverlapIsRefused) {
  // A negative gap lets two parts' footprints touch.
  EXPECT_EQ(error_key(R"({"parts": {"min_gap_mm": -5}})"), "parts.min_gap_mm");
  // 2 s at 16.99 mm/s is 34 mm on average, below the 28.3 + 20 mm minimum.
  EXPECT_EQ(error_key(R"({"parts": {"mean_interval_s": 2}})"), "parts.mean_interval_s");
  // So is a gap that leaves no room for the random part of the spacing.
  EXPECT_EQ(error_key(R"({"parts": {"min_gap_mm": 200}})"), "parts.mean_interval_s");
  // A faster belt makes the same interval acceptable.
  EXPECT_NO_THROW(parse_scenario_text(
      R"({"belt": {"speed_mm_s": 40}, "parts": {"mean_interval_s": 2}})", "test"));
}

TEST(ConveyorScenario, GeometryThatCannotWorkIsRefused) {
  EXPECT_EQ(error_key(R"({"belt": {"y_min_mm": 100, "y_max_mm": 110}})"), "belt.y_max_mm");
  EXPECT_EQ(error_key(R"({"belt": {"start_x_mm": 100, "end_x_mm": 50}})"), "belt.end_x_mm");
  // 1280x720 sees 264.7 mm down; 640x480 would see this belt.
  EXPECT_EQ(error_key(R"({"belt": {"y_min_mm": 230, "y_max_mm": 270},
                          "surround": {"base_centre_mm": [100, 40]},
                          "camera": {"width_px": 1280, "height_px": 720}})"),
            "belt.y_max_mm");
  EXPECT_EQ(error_key(R"({"belt": {"y_min_mm": 1, "y_max_mm": 40}})"), "belt.y_min_mm");
  EXPECT_EQ(error_key(R"({"surround": {"bin_centre_mm": [300, 100]}})"), "surround.bin_centre_mm");
  EXPECT_EQ(error_key(R"({"surround": {"base_centre_mm": [300, 140]}})"),
            "surround.base_centre_mm");
  EXPECT_EQ(error_key(R"({"parts": {"orientation_spread_deg": 60}})"),
            "parts.orientation_spread_deg");
  EXPECT_EQ(error_key(R"({"camera": {"width_px": 100}})"), "camera.width_px");
  EXPECT_EQ(error_key(R"({"camera": {"height_px": 4000000000}})"), "camera.height_px");
  EXPECT_EQ(error_key(R"({"parts": {"colours": []}})"), "parts.colours");
  EXPECT_EQ(error_key(R"({"parts": {"colours": [{"name": "a", "bgr": [1, 2, 3], "weight": 0}]}})"),
            "parts.colours[0].weight");
  EXPECT_EQ(error_key(R"({"light": {"step_mean_interval_s": 0.5}})"), "light.step_mean_interval_s");
}

TEST(ConveyorScenario, WrongTypesAreNamed) {
  EXPECT_EQ(error_key(R"({"belt": {"speed_mm_s": "fast"}})"), "belt.speed_mm_s");
  EXPECT_EQ(error_key(R"({"belt": []})"), "belt");
  EXPECT_EQ(error_key(R"({"seed": -1})"), "seed");
  EXPECT_EQ(error_key(R"({"seed": 1.5})"), "seed");
  EXPECT_EQ(error_key(R"({"camera": {"width_px": 640.5}})"), "camera.width_px");
  EXPECT_EQ(error_key(R"({"parts": {"colours": [{"name": "a", "bgr": [1, 2, 300]}]}})"),
            "parts.colours[0].bgr[2]");
  EXPECT_EQ(error_key(R"({"parts": {"colours": [{"name": "a", "bgr": [1, 2]}]}})"),
            "parts.colours[0].bgr");
  EXPECT_EQ(error_key(R"({"parts": {"colours": [{"bgr": [1, 2, 3]}]}})"), "parts.colours[0].name");
  EXPECT_EQ(error_key(R"({"parts": {"colours": [{"name": "", "bgr": [1, 2, 3]}]}})"),
            "parts.colours[0].name");
  EXPECT_EQ(error_key(R"({"surround": {"bin_centre_mm": [1]}})"), "surround.bin_centre_mm");
}

TEST(ConveyorScenario, MalformedTextAndDuplicateKeys) {
  EXPECT_EQ(error_key(R"({"belt": {"speed_mm_s": 1, "speed_mm_s": 2}})"), "belt.speed_mm_s");
  EXPECT_EQ(error_key(R"({"belt": )"), "");
  EXPECT_EQ(error_key(R"([1, 2])"), "");
  try {
    parse_scenario_text("{", "cell.json");
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("cell.json"), std::string::npos) << e.what();
  }
}

TEST(ConveyorScenario, AMissingFileIsAUsageError) {
  try {
    load_scenario("/nonexistent/cell.json");
    ADD_FAILURE() << "loaded a missing file";
  } catch (const cli::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cell.json"), std::string::npos);
  }
}

}  // namespace
}  // namespace relay::sim_conveyor

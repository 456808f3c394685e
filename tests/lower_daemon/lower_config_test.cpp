#include "relay/lower/lower_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "relay/cli/cli.hpp"
#include "test_database.hpp"

namespace relay::lower {
namespace {

std::filesystem::path write_config(const std::string& json) {
  const auto path =
      std::filesystem::temp_directory_path() / ("lower_" + testing::unique_suffix() + ".json");
  std::ofstream(path) << json;
  return path;
}

TEST(LowerConfig, ReadsEveryFieldAndKeepsDefaultsForTheRest) {
  const auto path = write_config(R"({"robot_id": 7, "poll_period_ms": 50, "notify": false,
      "can": "slcan:/tmp/x", "node_ids": [5, 6, 7, 8],
      "limits": {"max_speed_mps": 0.3, "clock_skew_ms": 100},
      "platform": {"wheel_diameter_mm": 100}})");
  const LowerConfig c = load_lower_config(path);
  EXPECT_EQ(c.robot_id, 7);
  EXPECT_EQ(c.poll_period.count(), 50);
  EXPECT_FALSE(c.notify);
  EXPECT_EQ(c.can, "slcan:/tmp/x");
  EXPECT_EQ(c.node_ids[3], 8);
  EXPECT_DOUBLE_EQ(c.limits.max_speed_mps, 0.3);
  EXPECT_EQ(c.limits.clock_skew_allowance.count(), 100);
  EXPECT_DOUBLE_EQ(c.platform.wheel_diameter_m, 0.1);
  EXPECT_DOUBLE_EQ(c.platform.gear_ratio, 16.0);
  EXPECT_EQ(c.db_timeout.count(), 500);
  std::filesystem::remove(path);
}

TEST(LowerConfig, RejectsUnknownKeysAndBadValuesNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"robot_idd": 1})", "robot_idd"},
      {R"({"limits": {"max_sped_mps": 1}})", "limits.max_sped_mps"},
      {R"({"poll_period_ms": 0})", "poll_period_ms"},
      {R"({"poll_period_ms": "fast"})", "poll_period_ms"},
      {R"({"notify": 1})", "notify"},
      {R"({"node_ids": [1, 2, 3]})", "node_ids"},
      {R"({"node_ids": [1, 2, 3, 300]})", "node_ids"},
      {R"({"limits": {"max_speed_mps": -1}})", "limits.max_speed_mps"},
      {R"({"platform": 5})", "platform"},
      {R"([1, 2])", "object"},
      {R"({"robot_id": 1,)", "JSON"},
  };
  for (const auto& [json, key] : bad) {
    const auto path = write_config(json);
    try {
      load_lower_config(path);
      ADD_FAILURE() << "accepted " << json;
    } catch (const cli::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << json << ": " << e.what();
    }
    std::filesystem::remove(path);
  }
  EXPECT_THROW(load_lower_config("/nonexistent/lower.json"), cli::UsageError);
}

}  // namespace
}  // namespace relay::lower

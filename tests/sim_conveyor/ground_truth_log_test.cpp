#include "relay/sim_conveyor/ground_truth_log.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/sim_conveyor/belt_world.hpp"
#include "relay/sim_conveyor/overhead_camera.hpp"

namespace relay::sim_conveyor {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("sim_conveyor_" + std::to_string(::getpid()) + "_" + name);
}

TEST(GroundTruthLog, OneJsonLinePerFrameWithEveryPart) {
  const ConveyorScenario s;
  BeltWorld world(s);
  OverheadCamera camera(s);
  const auto path = temp_file("truth.jsonl");
  std::vector<FrameTruth> written;
  {
    GroundTruthLog log(path, s);
    for (int i = 0; i < 400; ++i) {
      world.step(0.25);
      if (i == 200 && !world.parts().empty()) world.remove_part(world.parts().front().id);
      written.push_back(camera.truth(world, world.time_s()));
      log.write(written.back());
    }
  }
  std::ifstream in(path);
  std::string line;
  std::size_t n = 0;
  std::size_t parts_seen = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(n, written.size());
    const FrameTruth& t = written[n++];
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_DOUBLE_EQ(j.at("t_s").get<double>(), t.time_s);
    EXPECT_DOUBLE_EQ(j.at("belt_speed_mm_s").get<double>(), t.belt_speed_mm_s);
    EXPECT_DOUBLE_EQ(j.at("belt_travel_mm").get<double>(), t.belt_travel_mm);
    EXPECT_DOUBLE_EQ(j.at("light_gain").get<double>(), t.light.gain);
    EXPECT_EQ(j.at("removed").get<std::size_t>(), t.removed_count);
    EXPECT_EQ(j.at("departed").get<std::size_t>(), t.departed_count);
    EXPECT_EQ(j.at("width_px").get<int>(), 640);
    const auto& parts = j.at("parts");
    ASSERT_EQ(parts.size(), t.parts.size());
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const PartInFrame& p = t.parts[i];
      EXPECT_EQ(parts[i].at("id").get<int>(), p.part.id);
      EXPECT_DOUBLE_EQ(parts[i].at("x_mm").get<double>(), p.part.x_mm);
      EXPECT_DOUBLE_EQ(parts[i].at("y_mm").get<double>(), p.part.y_mm);
      EXPECT_DOUBLE_EQ(parts[i].at("u_px").get<double>(), p.u_px);
      EXPECT_EQ(parts[i].at("colour").get<std::string>(),
                s.parts.colours[p.part.colour_index].name);
      EXPECT_EQ(parts[i].at("visible").get<bool>(), p.visible);
      EXPECT_EQ(parts[i].at("fully_inside").get<bool>(), p.fully_inside);
      EXPECT_EQ(parts[i].at("on_belt").get<bool>(), p.part.on_belt);
      ++parts_seen;
    }
  }
  EXPECT_EQ(n, written.size());
  EXPECT_GT(parts_seen, 100u);
  EXPECT_EQ(written.back().removed_count, 1u);
  std::filesystem::remove(path);
}

TEST(GroundTruthLog, AFileThatCannotBeCreatedIsAnError) {
  EXPECT_THROW(GroundTruthLog("/nonexistent-dir/truth.jsonl", ConveyorScenario{}),
               std::runtime_error);
}

}  // namespace
}  // namespace relay::sim_conveyor

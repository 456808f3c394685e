#include "relay/sim_conveyor/ground_truth_log.hpp"

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace relay::sim_conveyor {

GroundTruthLog::GroundTruthLog(const std::filesystem::path& path, const ConveyorScenario& scenario)
    : file_(std::fopen(path.c_str(), "w")), path_(path), scenario_(scenario) {
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create ground-truth log " + path.string() + ": " +
                             std::strerror(errno));
  }
}

GroundTruthLog::~GroundTruthLog() {
  if (file_ != nullptr) std::fclose(file_);
}

std::string GroundTruthLog::format(const FrameTruth& t, const ConveyorScenario& scenario) {
  nlohmann::ordered_json line = {
      {"t_s", t.time_s},
      {"belt_speed_mm_s", t.belt_speed_mm_s},
      {"belt_travel_mm", t.belt_travel_mm},
      {"light_gain", t.light.gain},
      {"light_offset_grey", t.light.offset_grey},
      {"lamp_on", t.light.lamp_on},
      {"arrived", t.arrived_count},
      {"removed", t.removed_count},
      {"departed", t.departed_count},
      {"width_px", t.width_px},
      {"height_px", t.height_px},
      {"px_per_mm", t.px_per_mm},
  };
  nlohmann::ordered_json parts = nlohmann::ordered_json::array();
  for (const PartInFrame& p : t.parts) {
    const auto& colours = scenario.parts.colours;
    parts.push_back({
        {"id", p.part.id},
        {"x_mm", p.part.x_mm},
        {"y_mm", p.part.y_mm},
        {"orientation_deg", p.part.orientation_deg},
        {"colour", p.part.colour_index < colours.size() ? colours[p.part.colour_index].name
                                                        : std::string("?")},
        {"on_belt", p.part.on_belt},
        {"entered_at_s", p.part.entered_at_s},
        {"u_px", p.u_px},
        {"v_px", p.v_px},
        {"visible", p.visible},
        {"fully_inside", p.fully_inside},
    });
  }
  line["parts"] = std::move(parts);
  return line.dump();
}

void GroundTruthLog::write(const FrameTruth& truth) {
  const std::string line = format(truth, scenario_) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    throw std::runtime_error("cannot write ground-truth log " + path_.string() + ": " +
                             std::strerror(errno));
  }
}

}  // namespace relay::sim_conveyor

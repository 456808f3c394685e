#pragma once

// What the benchmark shows of each part: the printed table, the CSV file and the PNG chart in
// --out, every row carrying the allocation setting the run had.
#include <filesystem>
#include <string>
#include <vector>

#include "detector_timing.hpp"
#include "matching_quality.hpp"
#include "pipeline_rate.hpp"

namespace relay::bench::perception_bench {

struct Output {
  std::filesystem::path dir;
  std::string allocation;
};

// detect_describe.csv, detect_describe_ms.png. `frames` timed frames.
void report_detectors(const Output& out, const std::vector<DetectorTiming>& timings, int frames);
// matching_graf.csv, matching_wrong_share.png.
void report_graf(const Output& out, const std::vector<GrafRow>& graf);
// recognition_box.csv.
void report_box(const Output& out, const std::vector<BoxRow>& box);
// pipeline.csv, pipeline_fps.png.
void report_pipeline(const Output& out, const std::vector<PipelineRow>& pipeline);
// The targets checked against this run's figures: printed and targets.csv.
void report_targets(const Output& out, const std::vector<DetectorTiming>& timings,
                    const std::vector<GrafRow>& graf, const std::vector<PipelineRow>& pipeline);

}  // namespace relay::bench::perception_bench

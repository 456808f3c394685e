#include "relay/bench/perception_bench.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "bench_common.hpp"
#include "bench_output.hpp"
#include "bench_scenes.hpp"
#include "detector_timing.hpp"
#include "matching_quality.hpp"
#include "pipeline_rate.hpp"
#include "relay/perception/surf.hpp"

namespace relay::bench {

int run_perception_bench(const PerceptionBenchOptions& o, const std::string& allocation) {
  using namespace perception_bench;
  const Output out{o.out, allocation};
  std::filesystem::create_directories(out.dir);
  const int all_threads = o.threads > 0
                              ? o.threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int saved_threads = cv::getNumThreads();
  std::printf("allocation: %s (applied at start; every method below runs under it)\n",
              allocation.c_str());
  const auto started = Clock::now();
  const cv::Mat tmpl = load_gray(o.data, "box.png");
  const GrafPair graf_pair = load_graf(o.data);

  spdlog::info("bench: synthesizing {} + {} warm-up frames at 640x480", o.frames, kWarmupFrames);
  const BenchFrames frames = make_frames(tmpl, o.frames);

  // 1. Table 1.
  spdlog::info("bench: detect + describe, {} frames, 1 and {} thread(s)", o.frames, all_threads);
  const std::vector<DetectorTiming> timings = bench_detectors(frames, graf_pair.g1, all_threads);
  report_detectors(out, timings, o.frames);

  // 2. Matching.
  cv::setNumThreads(all_threads);
  spdlog::info("bench: matching graf1 -> graf3 and box -> box_in_scene");
  std::vector<GrafRow> graf =
      bench_graf(graf_pair, relay::perception::Surf::create(), "SURF (ours)", true);
  const std::vector<GrafRow> graf_sift =
      bench_graf(graf_pair, cv::SIFT::create(), "SIFT (OpenCV)", false);
  graf.insert(graf.end(), graf_sift.begin(), graf_sift.end());
  report_graf(out, graf);
  report_box(out, bench_box(o.data));

  // 3. Pipeline.
  spdlog::info("bench: whole pipeline on one core, {} frames", frames.all.size());
  const std::vector<PipelineRow> pipeline =
      bench_pipeline(tmpl, frames, out.dir / "pipeline_overlay.png");
  report_pipeline(out, pipeline);

  report_targets(out, timings, graf, pipeline);

  cv::setNumThreads(saved_threads);
  std::printf("\nwrote CSV and PNG to %s in %.1f s\n", out.dir.string().c_str(),
              ms_since(started) / 1000.0);
  return 0;
}

}  // namespace relay::bench

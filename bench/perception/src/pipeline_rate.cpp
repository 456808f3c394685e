#include "pipeline_rate.hpp"

#include <algorithm>

#include "bench_common.hpp"
#include "relay/perception/overlay.hpp"
#include "relay/perception/perception_pipeline.hpp"
#include "relay/summary_stats.hpp"

namespace relay::bench::perception_bench {

using namespace relay::perception;

std::vector<PipelineRow> bench_pipeline(const cv::Mat& tmpl, const BenchFrames& b,
                                        const std::filesystem::path& overlay_path) {
  cv::setNumThreads(1);
  struct Variant {
    std::string name;
    PipelineConfig config;
  };
  std::vector<Variant> variants;
  variants.push_back({kDefaultVariant, PipelineConfig{}});
  PipelineConfig core;
  core.detect_obstacles = false;
  core.select_grasp = false;
  variants.push_back({kCoreVariant, core});
  PipelineConfig full_res_gmm;
  full_res_gmm.motion.model_downscale = 1;
  variants.push_back({"MOG color full-res GMM", full_res_gmm});
  PipelineConfig gray;
  gray.motion.grayscale = true;
  variants.push_back({"MOG gray", gray});
  PipelineConfig mog2;
  mog2.motion.model = MotionDetectorConfig::Model::kMog2;
  variants.push_back({"MOG2 color", mog2});
  PipelineConfig no_window;
  no_window.attention.enabled = false;
  variants.push_back({"no window (full frame)", no_window});

  std::vector<PipelineRow> rows;
  for (const Variant& v : variants) {
    PerceptionPipeline pipeline(tmpl, v.config);
    PipelineRow row;
    row.variant = v.name;
    std::vector<double> ms;
    double cpu_total = 0.0;
    for (std::size_t i = 0; i < b.all.size(); ++i) {
      const auto t0 = Clock::now();
      const double c0 = cpu_ms();
      const FrameReport r = pipeline.process(b.all[i].image, i, std::chrono::system_clock::now());
      ms.push_back(ms_since(t0));
      cpu_total += cpu_ms() - c0;
      ++row.frames;
      if (rows.empty() && i + 1 == b.all.size()) {
        write_overlay_png(overlay_path.string(), b.all[i].image, r);
      }
      if (!r.track.recognition.recognized) continue;
      ++row.recognized;
      if (r.track.mode == SearchMode::kWindow) ++row.window_frames;
      for (int k = 0; k < 4; ++k) {
        row.max_corner_error_px =
            std::max(row.max_corner_error_px,
                     cv::norm(r.track.recognition.corners[k] - b.all[i].corners[k]));
      }
    }
    row.median_ms = relay::percentile(ms, 0.5);
    double sum = 0.0;
    for (double m : ms) sum += m;
    row.mean_ms = sum / static_cast<double>(ms.size());
    row.fps = 1000.0 / row.mean_ms;
    row.cpu_fps = 1000.0 * row.frames / cpu_total;
    rows.push_back(row);
  }
  return rows;
}

}  // namespace relay::bench::perception_bench

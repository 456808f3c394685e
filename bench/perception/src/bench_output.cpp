#include "bench_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bench_common.hpp"
#include "relay/perception/attention_tracker.hpp"
#include "relay/perception/surf.hpp"
#include "relay/perception/target_recognizer.hpp"
#include "relay/report/grouped_bar_chart.hpp"

namespace relay::bench::perception_bench {

using relay::perception::AttentionConfig;
using relay::perception::RecognizerConfig;
using relay::perception::Surf;

namespace {

std::string group_of(const DetectorTiming& t) {
  return t.case_name + " " + std::to_string(t.threads) + "T";
}

std::size_t index_of(std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end()) return static_cast<std::size_t>(it - names.begin());
  names.push_back(name);
  return names.size() - 1;
}

}  // namespace

void report_detectors(const Output& out, const std::vector<DetectorTiming>& timings, int frames) {
  {
    auto csv = open_csv(out.dir / "detect_describe.csv",
                        "detector,threads,case,median_ms,p90_ms,median_keypoints,median_cpu_ms,"
                        "allocation");
    for (const auto& t : timings) {
      csv << '"' << t.detector << "\"," << t.threads << ",\"" << t.case_name << "\"," << t.median_ms
          << ',' << t.p90_ms << ',' << t.median_keypoints << ',' << t.median_cpu_ms << ",\""
          << out.allocation << "\"\n";
    }
  }
  std::printf(
      "\n== Detect + describe at 640x480, median over %d frames (graf1: %d runs) (grasping paper "
      "Table 1: 110 / 77 / 17 ms on a 2.53 GHz Core 2 Duo) ==\n",
      frames, std::min(frames, kGrafTimingRuns));
  std::printf("%-15s %7s %-20s %10s %10s %10s %10s\n", "detector", "threads", "case", "median_ms",
              "p90_ms", "cpu_ms", "keypoints");
  for (const auto& t : timings) {
    std::printf("%-15s %7d %-20s %10.2f %10.2f %10.2f %10.0f\n", t.detector.c_str(), t.threads,
                t.case_name.c_str(), t.median_ms, t.p90_ms, t.median_cpu_ms, t.median_keypoints);
  }
  std::printf(
      "%s: every detector keeps its %d strongest keypoints in the window, the tracker's budget "
      "(RecognizerConfig::window_max_keypoints): our SURF searches the window in place, SIFT and "
      "ORB (nfeatures=%d) describe the cropped window; the window is where the tracker searches: "
      "the previous frame's box%s, grown by %.0f%% of its size plus %d px\n"
      "SURF response kernels: %s\n",
      window_case_name().c_str(), window_keypoint_budget(), window_keypoint_budget(),
      AttentionConfig{}.predict_motion ? " moved by its last displacement" : "",
      100.0 * AttentionConfig{}.margin_fraction, AttentionConfig{}.margin_px,
      Surf::response_kernels());

  relay::report::GroupedBarChart chart;
  chart.title =
      "Detect + describe, 640x480, median ms (lower is better); window: every detector "
      "capped at " +
      std::to_string(window_keypoint_budget()) + " keypoints";
  chart.value_label = "ms";
  chart.width_px = 1600;
  for (const auto& t : timings) {
    index_of(chart.groups, group_of(t));
    index_of(chart.series, t.detector);
  }
  chart.values.assign(chart.series.size(), std::vector<double>(chart.groups.size(), std::nan("")));
  for (const auto& t : timings) {
    chart.values[index_of(chart.series, t.detector)][index_of(chart.groups, group_of(t))] =
        t.median_ms;
  }
  relay::report::write_grouped_bar_chart(out.dir / "detect_describe_ms.png", chart);
}

void report_graf(const Output& out, const std::vector<GrafRow>& graf) {
  {
    auto csv = open_csv(out.dir / "matching_graf.csv",
                        "detector,method,template_keypoints,scene_keypoints,matches_after_ratio,"
                        "wrong_before_ransac,inliers,correct_inliers,wrong_after_ransac,"
                        "gross_after_ransac,ransac_ms,allocation");
    for (const auto& r : graf) {
      csv << '"' << r.detector << "\"," << r.method << ',' << r.template_keypoints << ','
          << r.scene_keypoints << ',' << r.matches << ',' << r.wrong_before << ',' << r.inliers
          << ',' << r.correct_inliers << ',' << r.wrong_after << ',' << r.gross_after << ','
          << r.ransac_ms << ",\"" << out.allocation << "\"\n";
    }
  }
  std::printf(
      "\n== graf1 -> graf3 resized to 640x480 (H' = S H1to3p S^-1), ratio 0.65, wrong = "
      "reprojection error > 3 px, gross > 10 px (mobile-robot paper Table 4: 242 matches "
      "19.01%% wrong -> RANSAC 106, 3.78%% wrong) ==\n");
  std::printf("%-14s %-14s %6s %6s %7s %9s %8s %8s %10s %9s %9s\n", "detector", "method", "kp_1",
              "kp_3", "matches", "wrong_pre", "inliers", "correct", "wrong_post", "gross_post",
              "ransac_ms");
  for (const auto& r : graf) {
    std::printf("%-14s %-14s %6d %6d %7d %8.2f%% %8d %8d %9.2f%% %8.2f%% %9.2f\n",
                r.detector.c_str(), r.method.c_str(), r.template_keypoints, r.scene_keypoints,
                r.matches, 100.0 * r.wrong_before, r.inliers, r.correct_inliers,
                100.0 * r.wrong_after, 100.0 * r.gross_after, r.ransac_ms);
  }
  relay::report::GroupedBarChart chart;
  chart.title = "graf1->graf3: wrong matches, % (ratio 0.65, >3 px under ground truth)";
  chart.value_label = "% wrong";
  chart.groups.push_back("before RANSAC");
  for (int m : homography_methods()) chart.groups.push_back(method_name(m));
  chart.series = {"SURF (ours)", "SIFT (OpenCV)", "paper (SURF)"};
  chart.values.assign(3, std::vector<double>(chart.groups.size(), std::nan("")));
  for (std::size_t s = 0; s < 2; ++s) {
    const auto first = std::find_if(
        graf.begin(), graf.end(), [&](const GrafRow& r) { return r.detector == chart.series[s]; });
    if (first == graf.end()) continue;
    chart.values[s][0] = 100.0 * first->wrong_before;
    for (const auto& r : graf) {
      if (r.detector != chart.series[s]) continue;
      chart.values[s][index_of(chart.groups, r.method)] = 100.0 * r.wrong_after;
    }
  }
  chart.values[2][0] = 19.01;
  chart.values[2][1] = 3.78;
  relay::report::write_grouped_bar_chart(out.dir / "matching_wrong_share.png", chart);
}

void report_box(const Output& out, const std::vector<BoxRow>& box) {
  {
    auto csv = open_csv(out.dir / "recognition_box.csv",
                        "method,recognized,matches_after_ratio,inliers,max_corner_error_px,"
                        "allocation");
    for (const auto& r : box) {
      csv << r.method << ',' << (r.recognized ? 1 : 0) << ',' << r.matches << ',' << r.inliers
          << ',' << r.corner_error_px << ",\"" << out.allocation << "\"\n";
    }
  }
  std::printf(
      "\n== box.png -> box_in_scene.png (corner error against an independent SIFT "
      "estimate) ==\n");
  std::printf("%-14s %10s %7s %8s %14s\n", "method", "recognized", "matches", "inliers",
              "corner_err_px");
  for (const auto& r : box) {
    std::printf("%-14s %10s %7d %8d %14.2f %s\n", r.method.c_str(), r.recognized ? "yes" : "no",
                r.matches, r.inliers, r.corner_error_px, r.reject_reason.c_str());
  }
}

void report_pipeline(const Output& out, const std::vector<PipelineRow>& pipeline) {
  {
    auto csv = open_csv(out.dir / "pipeline.csv",
                        "variant,frames,median_ms,mean_ms,fps,cpu_fps,recognized,window_frames,"
                        "max_corner_error_px,allocation");
    for (const auto& r : pipeline) {
      csv << '"' << r.variant << "\"," << r.frames << ',' << r.median_ms << ',' << r.mean_ms << ','
          << r.fps << ',' << r.cpu_fps << ',' << r.recognized << ',' << r.window_frames << ','
          << r.max_corner_error_px << ",\"" << out.allocation << "\"\n";
    }
  }
  std::printf(
      "\n== Per-frame pipeline (GMM + windowed SURF + match + RANSAC + obstacles + grasp unless "
      "named), 1 thread, synthesized 640x480; fps from wall time, cpu_fps from CPU time ==\n");
  std::printf("%-26s %6s %10s %8s %7s %7s %10s %8s %11s\n", "variant", "frames", "median_ms",
              "mean_ms", "fps", "cpu_fps", "recognized", "window", "max_err_px");
  for (const auto& r : pipeline) {
    std::printf("%-26s %6d %10.2f %8.2f %7.1f %7.1f %10d %8d %11.2f\n", r.variant.c_str(), r.frames,
                r.median_ms, r.mean_ms, r.fps, r.cpu_fps, r.recognized, r.window_frames,
                r.max_corner_error_px);
  }
  relay::report::GroupedBarChart chart;
  chart.title = "Per-frame pipeline, 1 thread, 640x480: frames per second";
  chart.value_label = "fps";
  chart.series = {"fps"};
  chart.values.assign(1, {});
  for (const auto& r : pipeline) {
    chart.groups.push_back(r.variant);
    chart.values[0].push_back(r.fps);
  }
  relay::report::write_grouped_bar_chart(out.dir / "pipeline_fps.png", chart);
}

void report_targets(const Output& out, const std::vector<DetectorTiming>& timings,
                    const std::vector<GrafRow>& graf, const std::vector<PipelineRow>& pipeline) {
  const auto timing = [&](const std::string& detector, const std::string& case_name) {
    for (const auto& t : timings) {
      if (t.detector == detector && t.threads == 1 && t.case_name == case_name) return t;
    }
    return DetectorTiming{};
  };
  const DetectorTiming surf_graf = timing("SURF (ours)", "graf1");
  const DetectorTiming sift_graf = timing("SIFT (OpenCV)", "graf1");
  const DetectorTiming surf_full = timing("SURF (ours)", "full frame");
  const DetectorTiming sift_full = timing("SIFT (OpenCV)", "full frame");
  const DetectorTiming surf_window = timing("SURF (ours)", window_case_name());
  // The recognizer's default method (MAGSAC++, see RecognizerConfig).
  GrafRow match;
  for (const auto& r : graf) {
    if (r.detector == "SURF (ours)" &&
        r.method == method_name(RecognizerConfig{}.homography_method))
      match = r;
  }
  double fps = 0.0, core_fps = 0.0;
  for (const auto& r : pipeline) {
    if (r.variant == kDefaultVariant) fps = r.fps;
    if (r.variant == kCoreVariant) core_fps = r.fps;
  }
  struct Target {
    std::string what;
    double value;
    std::string goal;
    bool met;
  };
  const std::vector<Target> targets{
      {"SURF graf1 640x480 keypoints", surf_graf.median_keypoints, "about 2000",
       surf_graf.median_keypoints >= 1700 && surf_graf.median_keypoints <= 2300},
      {"SURF graf1 640x480 1T ms", surf_graf.median_ms, "<= 25", surf_graf.median_ms <= 25.0},
      {"SIFT/SURF graf1 1T speed-up", sift_graf.median_ms / surf_graf.median_ms, ">= 3",
       sift_graf.median_ms >= 3.0 * surf_graf.median_ms},
      {"SURF full frame (synth.) 1T ms", surf_full.median_ms, "<= 25", surf_full.median_ms <= 25.0},
      {"SIFT/SURF full frame 1T speed-up", sift_full.median_ms / surf_full.median_ms, ">= 3",
       sift_full.median_ms >= 3.0 * surf_full.median_ms},
      {"SURF " + window_case_name() + " 1T ms", surf_window.median_ms, "<= 3",
       surf_window.median_ms <= 3.0},
      {"graf wrong after " + match.method + " %", 100.0 * match.wrong_after, "<= 1.5",
       match.wrong_after <= 0.015},
      {"graf correct inliers " + match.method, static_cast<double>(match.correct_inliers), ">= 80",
       match.correct_inliers >= 80},
      {"pipeline GMM+SURF+match+RANSAC fps", core_fps, ">= 60", core_fps >= 60.0},
      {"pipeline + obstacles + grasp fps", fps, "(>= 60)", fps >= 60.0},
  };
  auto csv = open_csv(out.dir / "targets.csv", "target,value,goal,met,allocation");
  std::printf("\n== Issue targets, this run (allocation: %s) ==\n", out.allocation.c_str());
  for (const auto& t : targets) {
    std::printf("%-36s %10.2f  %-11s %s\n", t.what.c_str(), t.value, t.goal.c_str(),
                t.met ? "met" : "MISSED");
    csv << '"' << t.what << "\"," << t.value << ",\"" << t.goal << "\"," << (t.met ? 1 : 0) << ",\""
        << out.allocation << "\"\n";
  }
}

}  // namespace relay::bench::perception_bench

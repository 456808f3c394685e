#include "relay/perception/perception_bench.hpp"

#include <malloc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bar_chart.hpp"
#include "relay/perception/attention_tracker.hpp"
#include "relay/perception/feature_matching.hpp"
#include "relay/perception/motion_detector.hpp"
#include "relay/perception/overlay.hpp"
#include "relay/perception/perception_pipeline.hpp"
#include "relay/perception/scene_synthesizer.hpp"
#include "relay/perception/surf.hpp"
#include "relay/perception/target_recognizer.hpp"

namespace relay::perception {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kWarmupFrames = 30;
constexpr double kWrongReprojectionPx = 3.0;
constexpr double kGrossReprojectionPx = 10.0;

struct Options {
  std::string out = "perception-bench";
  int frames = 20;
  int threads = 0;
  std::string data = "/usr/share/doc/opencv-doc/examples/data";
  std::string log_level = "info";
  std::string malloc_mode = "keep";
};

// glibc hands freed memory back to the kernel (heap trimming, and munmap of every block above the
// mmap threshold), and on these virtual machines faulting it in again costs more than the work: a
// reference run spent 7.5 s instead of 0.4 s in the kernel until it stopped returning memory. The
// setting is applied once at start, so every method runs under the same one, and is printed and
// written to every CSV.
std::string apply_malloc_mode(const std::string& mode) {
  if (mode == "default") return "glibc default (trim and mmap thresholds dynamic)";
  // 32 MiB is glibc's ceiling for M_MMAP_THRESHOLD on 64-bit; frames and pyramids stay below it.
  constexpr int kMmapThreshold = 32 * 1024 * 1024;
  constexpr int kTrimThreshold = 1024 * 1024 * 1024;
  if (mallopt(M_MMAP_THRESHOLD, kMmapThreshold) != 1 ||
      mallopt(M_TRIM_THRESHOLD, kTrimThreshold) != 1) {
    throw std::runtime_error("mallopt refused the thresholds");
  }
  return "keep: mallopt M_MMAP_THRESHOLD=32MiB M_TRIM_THRESHOLD=1GiB";
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of the whole process in ms. The machine is shared: next to wall time it shows what a
// step cost without the time other processes held the core (for 1-thread runs they coincide on an
// idle machine).
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

std::string method_name(int method) {
  switch (method) {
    case cv::RANSAC:
      return "RANSAC";
    case cv::USAC_DEFAULT:
      return "USAC_DEFAULT";
    case cv::USAC_MAGSAC:
      return "USAC_MAGSAC";
    case cv::USAC_ACCURATE:
      return "USAC_ACCURATE";
    default:
      return std::to_string(method);
  }
}

const std::vector<int>& homography_methods() {
  static const std::vector<int> methods{cv::RANSAC, cv::USAC_DEFAULT, cv::USAC_MAGSAC,
                                        cv::USAC_ACCURATE};
  return methods;
}

cv::Mat load_gray(const Options& o, const std::string& name) {
  const std::string path = (fs::path(o.data) / name).string();
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error("cannot read sample image '" + path + "'");
  return img;
}

void write_png(const fs::path& path, const cv::Mat& img) {
  if (!cv::imwrite(path.string(), img)) {
    throw std::runtime_error("cannot write '" + path.string() + "'");
  }
}

std::ofstream open_csv(const fs::path& path, const std::string& header) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
  out << header << '\n';
  return out;
}

// ---------------------------------------------------------------------------------------------
// Synthesized frames with what Table 1's three cases need.

struct BenchFrames {
  std::vector<SyntheticFrame> frames;  // the timed frames, after GMM warm-up
  std::vector<cv::Mat> gray;
  std::vector<cv::Mat> foreground;  // GMM mask per timed frame
  // Window of attention: where the tracker searches a frame after finding the target at its
  // true corners in the two frames before (moved by their displacement, grown by the margin).
  std::vector<cv::Rect> windows;
  std::vector<SyntheticFrame> all;  // warm-up + timed, for the pipeline
};

BenchFrames make_frames(const cv::Mat& tmpl, int count) {
  BenchFrames b;
  SceneConfig config;
  config.seed = 1;
  const SceneSynthesizer synth(tmpl, config);
  MotionDetector motion;
  const TargetRecognizer recognizer(tmpl);
  const AttentionTracker tracker(recognizer);
  const AttentionConfig attention;
  std::vector<cv::Rect> true_boxes;
  for (int i = 0; i < kWarmupFrames + count; ++i) {
    SyntheticFrame f = synth.render(i);
    const MotionResult m = motion.apply(f.image);
    b.all.push_back(f);
    const std::vector<cv::Point2f> quad(f.corners.begin(), f.corners.end());
    true_boxes.push_back(cv::boundingRect(quad) & cv::Rect(0, 0, f.image.cols, f.image.rows));
    if (i < kWarmupFrames) continue;
    cv::Mat gray;
    cv::cvtColor(f.image, gray, cv::COLOR_BGR2GRAY);
    const cv::Rect& last = true_boxes[i - 1];
    const cv::Rect& before = true_boxes[i - 2];
    const cv::Point motion_px =
        attention.predict_motion
            ? cv::Point(last.x + last.width / 2 - before.x - before.width / 2,
                        last.y + last.height / 2 - before.y - before.height / 2)
            : cv::Point();
    b.windows.push_back(tracker.search_window(last + motion_px, f.image.size()));
    b.gray.push_back(gray);
    b.foreground.push_back(m.foreground_mask);
    b.frames.push_back(std::move(f));
  }
  return b;
}

// ---------------------------------------------------------------------------------------------
// 1. Detect + describe, grasping paper Table 1.

struct DetectorTiming {
  std::string detector;
  int threads = 1;
  std::string case_name;
  double median_ms = 0.0;
  double p90_ms = 0.0;
  double median_keypoints = 0.0;
  double median_cpu_ms = 0.0;
};

// The graf pair at the 640x480 (both images are 800x640), with the ground-truth homography
// carried over: H' = S H S^-1, S = diag(sx, sy, 1).
struct GrafPair {
  cv::Mat g1, g3;
  cv::Mat H;  // CV_64F, g1 -> g3 at the resized scale
};

GrafPair load_graf(const Options& o) {
  GrafPair p;
  const cv::Mat g1 = load_gray(o, "graf1.png");
  const cv::Mat g3 = load_gray(o, "graf3.png");
  if (g1.size() != g3.size()) throw std::runtime_error("graf1 and graf3 differ in size");
  cv::FileStorage fs_h((fs::path(o.data) / "H1to3p.xml").string(), cv::FileStorage::READ);
  cv::Mat H;
  fs_h.getFirstTopLevelNode() >> H;
  if (H.empty()) throw std::runtime_error("cannot read H1to3p.xml from " + o.data);
  H.convertTo(H, CV_64F);
  const cv::Size target(640, 480);
  const double sx = static_cast<double>(target.width) / g1.cols;
  const double sy = static_cast<double>(target.height) / g1.rows;
  const cv::Matx33d S(sx, 0, 0, 0, sy, 0, 0, 0, 1);
  p.H = cv::Mat(S * cv::Matx33d(H) * S.inv());
  cv::resize(g1, p.g1, target, 0, 0, cv::INTER_AREA);
  cv::resize(g3, p.g3, target, 0, 0, cv::INTER_AREA);
  return p;
}

constexpr int kGrafTimingRuns = 20;

std::vector<DetectorTiming> bench_detectors(const BenchFrames& b, const cv::Mat& graf1,
                                            int all_threads) {
  struct Named {
    std::string name;
    cv::Ptr<cv::Feature2D> f;
  };
  const std::vector<Named> detectors{{"SURF (ours)", Surf::create()},
                                     {"SIFT (OpenCV)", cv::SIFT::create()},
                                     {"ORB (OpenCV)", cv::ORB::create()}};
  const std::vector<std::string> cases{"full frame", "GMM region", "window", "graf1"};
  std::vector<DetectorTiming> out;
  for (int threads : {1, all_threads}) {
    cv::setNumThreads(threads);
    for (const Named& d : detectors) {
      auto* surf = dynamic_cast<Surf*>(d.f.get());
      std::vector<std::vector<double>> ms(cases.size()), kps(cases.size()), cpu(cases.size());
      for (std::size_t i = 0; i < b.gray.size(); ++i) {
        for (std::size_t c = 0; c < cases.size(); ++c) {
          if (c == 3 && i >= static_cast<std::size_t>(kGrafTimingRuns)) continue;
          cv::Mat image = c == 3 ? graf1 : b.gray[i];
          cv::Mat mask;
          if (c == 1) {
            // S(x) = I(x) f(x): the background-subtracted image of the grasping paper.
            cv::Mat subtracted = cv::Mat::zeros(image.size(), image.type());
            image.copyTo(subtracted, b.foreground[i]);
            image = subtracted;
            mask = b.foreground[i];
          }
          std::vector<cv::KeyPoint> k;
          cv::Mat desc;
          const auto t0 = Clock::now();
          const double c0 = cpu_ms();
          if (c == 2 && surf != nullptr) {
            // Our SURF searches the window in place (as TargetRecognizer::extract does).
            surf->detect_and_compute_in(image, b.windows[i], k, desc,
                                        RecognizerConfig{}.window_max_keypoints);
          } else if (c == 2) {
            d.f->detectAndCompute(image(b.windows[i]), cv::noArray(), k, desc);
          } else {
            d.f->detectAndCompute(image, mask, k, desc);
          }
          ms[c].push_back(ms_since(t0));
          cpu[c].push_back(cpu_ms() - c0);
          kps[c].push_back(static_cast<double>(k.size()));
        }
      }
      for (std::size_t c = 0; c < cases.size(); ++c) {
        out.push_back({d.name, threads, cases[c], percentile(ms[c], 0.5), percentile(ms[c], 0.9),
                       percentile(kps[c], 0.5), percentile(cpu[c], 0.5)});
      }
      spdlog::debug("bench: {} with {} thread(s) done", d.name, threads);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// 2. Matching quality against ground truth.

struct GrafRow {
  std::string detector;
  std::string method;
  int template_keypoints = 0;
  int scene_keypoints = 0;
  int matches = 0;
  double wrong_before = 0.0;
  int inliers = 0;
  int correct_inliers = 0;
  double wrong_after = 0.0;
  // Inliers more than kGrossReprojectionPx off the ground truth: outright mismatches, as opposed to
  // the 3 to 10 px near misses of correct matches that H1to3p does not model exactly.
  double gross_after = 0.0;
  double ransac_ms = 0.0;
};

std::vector<GrafRow> bench_graf(const GrafPair& graf, cv::Ptr<cv::Feature2D> features,
                                const std::string& name, bool same_sign) {
  const cv::Mat& g1 = graf.g1;
  const cv::Mat& g3 = graf.g3;
  const cv::Mat& H = graf.H;
  FeatureSet a, b;
  features->detectAndCompute(g1, cv::noArray(), a.keypoints, a.descriptors);
  features->detectAndCompute(g3, cv::noArray(), b.keypoints, b.descriptors);
  RatioMatchConfig rc;
  rc.ratio = 0.65;
  rc.same_laplacian_sign = same_sign;
  const std::vector<cv::DMatch> matches = ratio_match(a, b, rc);
  std::vector<cv::Point2f> src, dst;
  for (const cv::DMatch& m : matches) {
    src.push_back(a.keypoints[m.queryIdx].pt);
    dst.push_back(b.keypoints[m.trainIdx].pt);
  }
  std::vector<char> correct(matches.size(), 0);
  std::vector<char> gross(matches.size(), 0);
  if (!src.empty()) {
    std::vector<cv::Point2f> projected;
    cv::perspectiveTransform(src, projected, H);
    for (std::size_t i = 0; i < src.size(); ++i) {
      const double error = cv::norm(projected[i] - dst[i]);
      correct[i] = error <= kWrongReprojectionPx ? 1 : 0;
      gross[i] = error > kGrossReprojectionPx ? 1 : 0;
    }
  }
  const int n_correct = static_cast<int>(std::count(correct.begin(), correct.end(), 1));
  std::vector<GrafRow> rows;
  for (int method : homography_methods()) {
    GrafRow r;
    r.detector = name;
    r.method = method_name(method);
    r.template_keypoints = static_cast<int>(a.size());
    r.scene_keypoints = static_cast<int>(b.size());
    r.matches = static_cast<int>(matches.size());
    r.wrong_before = matches.empty() ? 0.0 : 1.0 - static_cast<double>(n_correct) / matches.size();
    if (src.size() >= 4) {
      cv::Mat inliers;
      const auto t0 = Clock::now();
      cv::findHomography(src, dst, method, kWrongReprojectionPx, inliers, 2000, 0.995);
      r.ransac_ms = ms_since(t0);
      int gross_inliers = 0;
      for (int i = 0; i < inliers.rows; ++i) {
        if (!inliers.at<uchar>(i)) continue;
        ++r.inliers;
        r.correct_inliers += correct[i];
        gross_inliers += gross[i];
      }
      r.wrong_after =
          r.inliers > 0 ? 1.0 - static_cast<double>(r.correct_inliers) / r.inliers : 0.0;
      r.gross_after = r.inliers > 0 ? static_cast<double>(gross_inliers) / r.inliers : 0.0;
    }
    rows.push_back(r);
  }
  return rows;
}

struct BoxRow {
  std::string method;
  bool recognized = false;
  int matches = 0;
  int inliers = 0;
  double corner_error_px = 0.0;
  std::string reject_reason;
};

// Reference corners from an independent estimate: OpenCV SIFT, 0.75 ratio, RANSAC.
std::array<cv::Point2f, 4> sift_reference_corners(const cv::Mat& object, const cv::Mat& scene) {
  auto sift = cv::SIFT::create();
  FeatureSet a, b;
  sift->detectAndCompute(object, cv::noArray(), a.keypoints, a.descriptors);
  sift->detectAndCompute(scene, cv::noArray(), b.keypoints, b.descriptors);
  RatioMatchConfig rc;
  rc.ratio = 0.75;
  rc.same_laplacian_sign = false;
  std::vector<cv::Point2f> src, dst;
  for (const cv::DMatch& m : ratio_match(a, b, rc)) {
    src.push_back(a.keypoints[m.queryIdx].pt);
    dst.push_back(b.keypoints[m.trainIdx].pt);
  }
  if (src.size() < 4) throw std::runtime_error("SIFT reference found too few matches");
  const cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, 3.0);
  const float w = static_cast<float>(object.cols), h = static_cast<float>(object.rows);
  std::vector<cv::Point2f> c{{0, 0}, {w, 0}, {w, h}, {0, h}}, p;
  cv::perspectiveTransform(c, p, H);
  return {p[0], p[1], p[2], p[3]};
}

std::vector<BoxRow> bench_box(const Options& o) {
  const cv::Mat box = load_gray(o, "box.png");
  const cv::Mat scene = load_gray(o, "box_in_scene.png");
  const auto reference = sift_reference_corners(box, scene);
  std::vector<BoxRow> rows;
  for (int method : homography_methods()) {
    RecognizerConfig config;
    config.homography_method = method;
    const Recognition r = TargetRecognizer(box, config).recognize(scene);
    BoxRow row;
    row.method = method_name(method);
    row.recognized = r.recognized;
    row.matches = r.matches_before_ransac;
    row.inliers = r.inliers;
    row.reject_reason = r.reject_reason;
    for (int i = 0; i < 4; ++i) {
      row.corner_error_px = std::max(row.corner_error_px, cv::norm(r.corners[i] - reference[i]));
    }
    rows.push_back(row);
  }
  return rows;
}

// ---------------------------------------------------------------------------------------------
// 3. Whole per-frame pipeline on one core.

struct PipelineRow {
  std::string variant;
  int frames = 0;
  double median_ms = 0.0;
  double mean_ms = 0.0;
  double fps = 0.0;
  double cpu_fps = 0.0;  // from process CPU time: what the chain costs without preemption
  int recognized = 0;
  int window_frames = 0;
  double max_corner_error_px = 0.0;
};

// Also writes the overlay of the default variant's last frame to overlay_path.
std::vector<PipelineRow> bench_pipeline(const cv::Mat& tmpl, const BenchFrames& b,
                                        const fs::path& overlay_path) {
  cv::setNumThreads(1);
  struct Variant {
    std::string name;
    PipelineConfig config;
  };
  std::vector<Variant> variants;
  variants.push_back({"MOG color (default)", PipelineConfig{}});
  // The definition of the per-frame pipeline: GMM + windowed SURF + match + RANSAC.
  PipelineConfig core;
  core.detect_obstacles = false;
  core.select_grasp = false;
  variants.push_back({"GMM+SURF+match+RANSAC", core});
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
    row.median_ms = percentile(ms, 0.5);
    double sum = 0.0;
    for (double m : ms) sum += m;
    row.mean_ms = sum / static_cast<double>(ms.size());
    row.fps = 1000.0 / row.mean_ms;
    row.cpu_fps = 1000.0 * row.frames / cpu_total;
    rows.push_back(row);
  }
  return rows;
}

// ---------------------------------------------------------------------------------------------

// The targets, checked against this run's figures.
void print_targets(const std::vector<DetectorTiming>& timings, const std::vector<GrafRow>& graf,
                   const std::vector<PipelineRow>& pipeline, const std::string& allocation,
                   const fs::path& csv_path) {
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
  const DetectorTiming surf_window = timing("SURF (ours)", "window");
  // The recognizer's default method (MAGSAC++, see RecognizerConfig).
  GrafRow match;
  for (const auto& r : graf) {
    if (r.detector == "SURF (ours)" &&
        r.method == method_name(RecognizerConfig{}.homography_method))
      match = r;
  }
  double fps = 0.0, core_fps = 0.0;
  for (const auto& r : pipeline) {
    if (r.variant == "MOG color (default)") fps = r.fps;
    if (r.variant == "GMM+SURF+match+RANSAC") core_fps = r.fps;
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
      {"SURF window 1T ms", surf_window.median_ms, "<= 3", surf_window.median_ms <= 3.0},
      {"graf wrong after " + match.method + " %", 100.0 * match.wrong_after, "<= 1.5",
       match.wrong_after <= 0.015},
      {"graf correct inliers " + match.method, static_cast<double>(match.correct_inliers), ">= 80",
       match.correct_inliers >= 80},
      {"pipeline GMM+SURF+match+RANSAC fps", core_fps, ">= 60", core_fps >= 60.0},
      {"pipeline + obstacles + grasp fps", fps, "(>= 60)", fps >= 60.0},
  };
  auto csv = open_csv(csv_path, "target,value,goal,met,allocation");
  std::printf("\n== Issue targets, this run (allocation: %s) ==\n", allocation.c_str());
  for (const auto& t : targets) {
    std::printf("%-36s %10.2f  %-11s %s\n", t.what.c_str(), t.value, t.goal.c_str(),
                t.met ? "met" : "MISSED");
    csv << '"' << t.what << "\"," << t.value << ",\"" << t.goal << "\"," << (t.met ? 1 : 0) << ",\""
        << allocation << "\"\n";
  }
}

int run(const Options& o) {
  const fs::path out(o.out);
  fs::create_directories(out);
  const int all_threads = o.threads > 0
                              ? o.threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int saved_threads = cv::getNumThreads();
  const std::string allocation = apply_malloc_mode(o.malloc_mode);
  std::printf("allocation: %s (applied at start; every method below runs under it)\n",
              allocation.c_str());
  const auto started = Clock::now();
  const cv::Mat tmpl = load_gray(o, "box.png");
  const GrafPair graf_pair = load_graf(o);

  spdlog::info("bench: synthesizing {} + {} warm-up frames at 640x480", o.frames, kWarmupFrames);
  const BenchFrames frames = make_frames(tmpl, o.frames);

  // 1. Table 1.
  spdlog::info("bench: detect + describe, {} frames, 1 and {} thread(s)", o.frames, all_threads);
  const std::vector<DetectorTiming> timings = bench_detectors(frames, graf_pair.g1, all_threads);
  {
    auto csv = open_csv(out / "detect_describe.csv",
                        "detector,threads,case,median_ms,p90_ms,median_keypoints,median_cpu_ms,"
                        "allocation");
    for (const auto& t : timings) {
      csv << '"' << t.detector << "\"," << t.threads << ',' << t.case_name << ',' << t.median_ms
          << ',' << t.p90_ms << ',' << t.median_keypoints << ',' << t.median_cpu_ms << ",\""
          << allocation << "\"\n";
    }
  }
  std::printf(
      "\n== Detect + describe at 640x480, median over %d frames (graf1: %d runs) (grasping paper "
      "Table 1: 110 / 77 / 17 ms on a 2.53 GHz Core 2 Duo) ==\n",
      o.frames, std::min(o.frames, kGrafTimingRuns));
  std::printf("%-15s %7s %-11s %10s %10s %10s %10s\n", "detector", "threads", "case", "median_ms",
              "p90_ms", "cpu_ms", "keypoints");
  for (const auto& t : timings) {
    std::printf("%-15s %7d %-11s %10.2f %10.2f %10.2f %10.0f\n", t.detector.c_str(), t.threads,
                t.case_name.c_str(), t.median_ms, t.p90_ms, t.median_cpu_ms, t.median_keypoints);
  }
  std::printf(
      "window: our SURF keeps the %d strongest keypoints in the window, as the tracker does "
      "(RecognizerConfig::window_max_keypoints); SIFT and ORB describe the cropped window; the "
      "window is where the tracker searches: the previous frame's box%s, grown by %.0f%% of its "
      "size plus %d px\n"
      "SURF response kernels: %s\n",
      RecognizerConfig{}.window_max_keypoints,
      AttentionConfig{}.predict_motion ? " moved by its last displacement" : "",
      100.0 * AttentionConfig{}.margin_fraction, AttentionConfig{}.margin_px,
      Surf::response_kernels());
  {
    BarChart chart;
    chart.title = "Detect + describe, 640x480, median ms (lower is better)";
    chart.unit = "ms";
    std::vector<std::string> detectors;
    for (const auto& t : timings) {
      const std::string group = t.case_name + " " + std::to_string(t.threads) + "T";
      if (std::find(chart.groups.begin(), chart.groups.end(), group) == chart.groups.end()) {
        chart.groups.push_back(group);
      }
      if (std::find(chart.series.begin(), chart.series.end(), t.detector) == chart.series.end()) {
        chart.series.push_back(t.detector);
      }
    }
    chart.values.assign(chart.series.size(),
                        std::vector<double>(chart.groups.size(), std::nan("")));
    for (const auto& t : timings) {
      const std::string group = t.case_name + " " + std::to_string(t.threads) + "T";
      const auto g =
          std::find(chart.groups.begin(), chart.groups.end(), group) - chart.groups.begin();
      const auto s =
          std::find(chart.series.begin(), chart.series.end(), t.detector) - chart.series.begin();
      chart.values[s][g] = t.median_ms;
    }
    write_png(out / "detect_describe_ms.png", draw_bar_chart(chart));
  }

  // 2. Matching.
  cv::setNumThreads(all_threads);
  spdlog::info("bench: matching graf1 -> graf3 and box -> box_in_scene");
  std::vector<GrafRow> graf = bench_graf(graf_pair, Surf::create(), "SURF (ours)", true);
  const std::vector<GrafRow> graf_sift =
      bench_graf(graf_pair, cv::SIFT::create(), "SIFT (OpenCV)", false);
  graf.insert(graf.end(), graf_sift.begin(), graf_sift.end());
  {
    auto csv = open_csv(out / "matching_graf.csv",
                        "detector,method,template_keypoints,scene_keypoints,matches_after_ratio,"
                        "wrong_before_ransac,inliers,correct_inliers,wrong_after_ransac,"
                        "gross_after_ransac,ransac_ms,allocation");
    for (const auto& r : graf) {
      csv << '"' << r.detector << "\"," << r.method << ',' << r.template_keypoints << ','
          << r.scene_keypoints << ',' << r.matches << ',' << r.wrong_before << ',' << r.inliers
          << ',' << r.correct_inliers << ',' << r.wrong_after << ',' << r.gross_after << ','
          << r.ransac_ms << ",\"" << allocation << "\"\n";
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
  {
    BarChart chart;
    chart.title = "graf1->graf3: wrong matches, % (ratio 0.65, >3 px under ground truth)";
    chart.unit = "% wrong";
    chart.groups.push_back("before RANSAC");
    for (int m : homography_methods()) chart.groups.push_back(method_name(m));
    chart.series = {"SURF (ours)", "SIFT (OpenCV)", "paper (SURF)"};
    chart.values.assign(3, std::vector<double>(chart.groups.size(), std::nan("")));
    for (std::size_t s = 0; s < 2; ++s) {
      const auto first = std::find_if(graf.begin(), graf.end(), [&](const GrafRow& r) {
        return r.detector == chart.series[s];
      });
      chart.values[s][0] = 100.0 * first->wrong_before;
      for (const auto& r : graf) {
        if (r.detector != chart.series[s]) continue;
        const auto g =
            std::find(chart.groups.begin(), chart.groups.end(), r.method) - chart.groups.begin();
        chart.values[s][g] = 100.0 * r.wrong_after;
      }
    }
    chart.values[2][0] = 19.01;
    chart.values[2][1] = 3.78;
    write_png(out / "matching_wrong_share.png", draw_bar_chart(chart));
  }

  const std::vector<BoxRow> box = bench_box(o);
  {
    auto csv = open_csv(out / "recognition_box.csv",
                        "method,recognized,matches_after_ratio,inliers,max_corner_error_px,"
                        "allocation");
    for (const auto& r : box) {
      csv << r.method << ',' << (r.recognized ? 1 : 0) << ',' << r.matches << ',' << r.inliers
          << ',' << r.corner_error_px << ",\"" << allocation << "\"\n";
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

  // 3. Pipeline.
  spdlog::info("bench: whole pipeline on one core, {} frames", frames.all.size());
  const std::vector<PipelineRow> pipeline =
      bench_pipeline(tmpl, frames, out / "pipeline_overlay.png");
  {
    auto csv = open_csv(out / "pipeline.csv",
                        "variant,frames,median_ms,mean_ms,fps,cpu_fps,recognized,window_frames,"
                        "max_corner_error_px,allocation");
    for (const auto& r : pipeline) {
      csv << '"' << r.variant << "\"," << r.frames << ',' << r.median_ms << ',' << r.mean_ms << ','
          << r.fps << ',' << r.cpu_fps << ',' << r.recognized << ',' << r.window_frames << ','
          << r.max_corner_error_px << ",\"" << allocation << "\"\n";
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
  {
    BarChart chart;
    chart.title = "Per-frame pipeline, 1 thread, 640x480: frames per second";
    chart.unit = "fps";
    chart.series = {"fps"};
    chart.values.assign(1, {});
    for (const auto& r : pipeline) {
      chart.groups.push_back(r.variant);
      chart.values[0].push_back(r.fps);
    }
    write_png(out / "pipeline_fps.png", draw_bar_chart(chart));
  }

  print_targets(timings, graf, pipeline, allocation, out / "targets.csv");

  cv::setNumThreads(saved_threads);
  std::printf("\nwrote CSV and PNG to %s in %.1f s\n", out.string().c_str(),
              ms_since(started) / 1000.0);
  return 0;
}

}  // namespace

int run_perception_bench(int argc, char** argv) {
  const std::string name = argc > 0 && argv[0] != nullptr ? fs::path(argv[0]).filename().string()
                                                          : "relay-bench-perception";
  Options o;
  po::options_description desc("Options");
  desc.add_options()("help,h", "show this help")(
      "out", po::value<std::string>(&o.out)->default_value(o.out), "output directory")(
      "frames", po::value<int>(&o.frames)->default_value(o.frames), "timed frames (>= 1)")(
      "threads", po::value<int>(&o.threads)->default_value(o.threads),
      "threads for the multi-threaded runs (0 = all cores)")(
      "data", po::value<std::string>(&o.data)->default_value(o.data),
      "OpenCV sample data directory (box.png, graf1.png, H1to3p.xml, ...)")(
      "log-level", po::value<std::string>(&o.log_level)->default_value(o.log_level),
      "trace|debug|info|warn|error")(
      "malloc", po::value<std::string>(&o.malloc_mode)->default_value(o.malloc_mode),
      "keep (freed memory stays with the process) | default (glibc's trimming)");
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(desc).run(), vm);
    po::notify(vm);
    if (o.frames < 1) throw po::error("--frames must be >= 1");
    if (o.threads < 0) throw po::error("--threads must be >= 0");
    if (o.malloc_mode != "keep" && o.malloc_mode != "default") {
      throw po::error("--malloc must be keep|default");
    }
    const std::vector<std::string> levels{"trace", "debug", "info", "warn", "error"};
    if (std::find(levels.begin(), levels.end(), o.log_level) == levels.end()) {
      throw po::error("--log-level must be trace|debug|info|warn|error");
    }
    const auto level = spdlog::level::from_str(o.log_level);
    spdlog::set_level(level);
  } catch (const po::error& e) {
    std::cerr << name << ": error: " << e.what() << '\n';
    return 2;
  }
  if (vm.count("help")) {
    std::cout << "Usage: " << name << " [options]\n"
              << "Perception benchmark: SURF / SIFT / ORB detect+describe times (full frame, GMM "
                 "region, window of attention), matching quality on graf1->graf3 and "
                 "box->box_in_scene, per-frame pipeline fps.\n\n"
              << desc;
    return 0;
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << name << ": error: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace relay::perception

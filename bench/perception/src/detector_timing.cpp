#include "detector_timing.hpp"

#include <spdlog/spdlog.h>

#include <opencv2/features2d.hpp>

#include "bench_common.hpp"
#include "relay/perception/surf.hpp"
#include "relay/perception/target_recognizer.hpp"
#include "relay/summary_stats.hpp"

namespace relay::bench::perception_bench {

using relay::perception::Surf;

int window_keypoint_budget() {
  return relay::perception::RecognizerConfig{}.window_max_keypoints;
}

std::string window_case_name() {
  return "window (" + std::to_string(window_keypoint_budget()) + " kp each)";
}

const std::vector<std::string>& detector_cases() {
  static const std::vector<std::string> cases{"full frame", "GMM region", window_case_name(),
                                              "graf1"};
  return cases;
}

std::vector<DetectorTiming> bench_detectors(const BenchFrames& b, const cv::Mat& graf1,
                                            int all_threads) {
  struct Named {
    std::string name;
    cv::Ptr<cv::Feature2D> f;
    // The same detector keeping the window budget's strongest keypoints (SIFT's and ORB's
    // nfeatures); our SURF takes the budget per call instead.
    cv::Ptr<cv::Feature2D> in_window;
  };
  const int budget = window_keypoint_budget();
  const std::vector<Named> detectors{
      {"SURF (ours)", Surf::create(), nullptr},
      {"SIFT (OpenCV)", cv::SIFT::create(), cv::SIFT::create(budget)},
      {"ORB (OpenCV)", cv::ORB::create(), cv::ORB::create(budget)}};
  const std::vector<std::string>& cases = detector_cases();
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
            surf->detect_and_compute_in(image, b.windows[i], k, desc, budget);
          } else if (c == 2) {
            d.in_window->detectAndCompute(image(b.windows[i]), cv::noArray(), k, desc);
          } else {
            d.f->detectAndCompute(image, mask, k, desc);
          }
          ms[c].push_back(ms_since(t0));
          cpu[c].push_back(cpu_ms() - c0);
          kps[c].push_back(static_cast<double>(k.size()));
        }
      }
      for (std::size_t c = 0; c < cases.size(); ++c) {
        out.push_back({d.name, threads, cases[c], relay::percentile(ms[c], 0.5),
                       relay::percentile(ms[c], 0.9), relay::percentile(kps[c], 0.5),
                       relay::percentile(cpu[c], 0.5)});
      }
      spdlog::debug("bench: {} with {} thread(s) done", d.name, threads);
    }
  }
  return out;
}

}  // namespace relay::bench::perception_bench

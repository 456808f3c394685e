#include "bench_scenes.hpp"

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "bench_common.hpp"
#include "relay/perception/attention_tracker.hpp"
#include "relay/perception/motion_detector.hpp"
#include "relay/perception/target_recognizer.hpp"

namespace relay::bench::perception_bench {

using namespace relay::perception;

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

GrafPair load_graf(const std::string& data_dir) {
  GrafPair p;
  const cv::Mat g1 = load_gray(data_dir, "graf1.png");
  const cv::Mat g3 = load_gray(data_dir, "graf3.png");
  if (g1.size() != g3.size()) throw std::runtime_error("graf1 and graf3 differ in size");
  cv::FileStorage fs_h((std::filesystem::path(data_dir) / "H1to3p.xml").string(),
                       cv::FileStorage::READ);
  cv::Mat H;
  fs_h.getFirstTopLevelNode() >> H;
  if (H.empty()) throw std::runtime_error("cannot read H1to3p.xml from " + data_dir);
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

}  // namespace relay::bench::perception_bench

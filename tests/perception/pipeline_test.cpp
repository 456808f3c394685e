#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "relay/perception/overlay.hpp"
#include "relay/perception/perception_pipeline.hpp"
#include "relay/perception/scene_synthesizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

// overlay.cpp outlines a recognized target in pure green (0, 220, 0), the only colour it draws
// with more green than red and blue: a pixel the overlay changed is of the outline when its
// change is mostly green (anti-aliasing blends it with the frame; a grasp bin's white edge drawn
// over it lightens it, adding as much blue and red as green), and green is its largest channel.
bool outline_green(const cv::Vec3b& drawn, const cv::Vec3b& frame) {
  const int b = drawn[0] - frame[0], g = drawn[1] - frame[1], r = drawn[2] - frame[2];
  return g - std::max(b, r) > 40 && drawn[1] > std::max(drawn[0], drawn[2]);
}

double distance_to_segment(cv::Point2f p, cv::Point2f a, cv::Point2f b) {
  const cv::Point2f ab = b - a;
  const float t = std::clamp((p - a).dot(ab) / std::max(ab.dot(ab), 1e-6f), 0.0f, 1.0f);
  return cv::norm(p - (a + t * ab));
}

// "" when the overlay's green outline runs along every edge of `corners` and nowhere else.
std::string target_outline_mismatch(const cv::Mat& overlay, const cv::Mat& frame,
                                    const std::array<cv::Point2f, 4>& corners) {
  cv::Mat frame_bgr;
  if (frame.channels() == 1) {
    cv::cvtColor(frame, frame_bgr, cv::COLOR_GRAY2BGR);
  } else {
    frame_bgr = frame;
  }
  constexpr double kNearPx = 4.0;  // a 2 px anti-aliased line, and rounding
  std::array<int, 4> along{};
  for (int r = 0; r < overlay.rows; ++r) {
    for (int c = 0; c < overlay.cols; ++c) {
      if (!outline_green(overlay.at<cv::Vec3b>(r, c), frame_bgr.at<cv::Vec3b>(r, c))) continue;
      const cv::Point2f p(static_cast<float>(c), static_cast<float>(r));
      bool near = false;
      for (int e = 0; e < 4; ++e) {
        if (distance_to_segment(p, corners[e], corners[(e + 1) % 4]) <= kNearPx) {
          ++along[e];
          near = true;
        }
      }
      if (!near) {
        const cv::Vec3b v = overlay.at<cv::Vec3b>(r, c);
        return "green (" + std::to_string(v[0]) + "," + std::to_string(v[1]) + "," +
               std::to_string(v[2]) + ") at (" + std::to_string(c) + ", " + std::to_string(r) +
               "), away from the target's edges";
      }
    }
  }
  for (int e = 0; e < 4; ++e) {
    const double length = cv::norm(corners[(e + 1) % 4] - corners[e]);
    if (along[e] < length) {
      return "edge " + std::to_string(e) + " (" + std::to_string(length) + " px) has only " +
             std::to_string(along[e]) + " green pixels along it";
    }
  }
  return "";
}

TEST(PerceptionPipeline, ReportsTargetMotionAndGraspForEveryFrame) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  SceneConfig scene;
  scene.seed = 2;
  scene.target_scale = 0.6;
  const SceneSynthesizer synth(box, scene);
  SyntheticFrameSource source(synth, 12);
  BoundedDetectionQueue queue;
  PerceptionPipeline pipeline(box, PipelineConfig{}, &queue);
  EXPECT_EQ(pipeline.run(source), 12u);

  std::vector<Detection> detections;
  queue.drain(detections);
  ASSERT_FALSE(detections.empty());
  std::vector<int> targets(12, 0), grasps(12, 0);
  int moving = 0;
  for (const Detection& d : detections) {
    ASSERT_LT(d.frame_seq, 12u);
    switch (d.kind) {
      case DetectionKind::kTarget: {
        ++targets[d.frame_seq];
        EXPECT_GE(d.inliers, pipeline.recognizer().config().min_inliers);
        EXPECT_GT(d.score, 0.f);
        EXPECT_LE(d.score, 1.f);
        const auto truth = synth.render(static_cast<int>(d.frame_seq)).corners;
        for (int i = 0; i < 4; ++i) {
          EXPECT_NEAR(d.corners[i].x_px, truth[i].x, 4.0);
          EXPECT_NEAR(d.corners[i].y_px, truth[i].y, 4.0);
        }
        break;
      }
      case DetectionKind::kGrasp:
        ++grasps[d.frame_seq];
        EXPECT_GT(d.w_px, 0);
        break;
      case DetectionKind::kMoving:
        ++moving;
        break;
      case DetectionKind::kObstacle:
        break;
    }
  }
  EXPECT_EQ(targets, std::vector<int>(12, 1));
  EXPECT_EQ(grasps, std::vector<int>(12, 1));
  EXPECT_GT(moving, 0);
  EXPECT_EQ(queue.dropped(), 0u);
}

TEST(PerceptionPipeline, ProcessReportsEachStageAndWritesOverlays) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, SceneConfig{});
  const auto dir = std::filesystem::temp_directory_path() /
                   ("relay_perception_overlay_" + std::to_string(::getpid()));
  PipelineConfig config;
  config.overlay_every_n_frames = 2;
  config.overlay_dir = dir.string();
  PerceptionPipeline pipeline(box, config);
  const auto now = std::chrono::system_clock::now();
  FrameReport last;
  for (int i = 0; i < 3; ++i) {
    last = pipeline.process(synth.render(i).image, static_cast<std::uint64_t>(i), now);
    EXPECT_TRUE(last.motion.has_value());
    EXPECT_TRUE(last.obstacles.has_value());
    EXPECT_EQ(last.frame_seq, static_cast<std::uint64_t>(i));
    EXPECT_EQ(last.time, now);
    EXPECT_GT(last.elapsed_ms, 0.0);
  }
  EXPECT_TRUE(last.track.recognition.recognized);
  EXPECT_TRUE(last.grasp.has_value());
  EXPECT_TRUE(std::filesystem::exists(dir / "overlay_000000.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "overlay_000001.png"));
  const cv::Mat written = cv::imread((dir / "overlay_000002.png").string());
  EXPECT_EQ(written.size(), cv::Size(640, 480));
  // The file is the overlay of frame 2 with its report (PNG is lossless) ...
  const cv::Mat drawn = draw_overlay(synth.render(2).image, last);
  ASSERT_EQ(written.size(), drawn.size());
  EXPECT_EQ(cv::norm(written, drawn, cv::NORM_INF), 0.0);
  // ... and it outlines the recognized target where the recognizer found it.
  EXPECT_EQ(target_outline_mismatch(written, synth.render(2).image, last.track.recognition.corners),
            "");
  EXPECT_THROW(write_overlay_png("/nonexistent/dir/x.png", synth.render(2).image, last),
               std::runtime_error);
  std::filesystem::remove_all(dir);

  const FrameReport empty = pipeline.process(cv::Mat(), 9, now);
  EXPECT_FALSE(empty.track.recognition.recognized);
  EXPECT_TRUE(empty.detections.empty());
}

TEST(PerceptionPipeline, RejectsOverlaysWithoutDirectory) {
  RELAY_REQUIRE_SAMPLE("box.png");
  PipelineConfig config;
  config.overlay_every_n_frames = 1;
  EXPECT_THROW(PerceptionPipeline(test::load_gray("box.png"), config), std::invalid_argument);
}

// A sink that refuses everything: the pipeline counts, never waits.
class RefusingSink final : public DetectionSink {
 public:
  bool offer(const Detection&) noexcept override {
    ++offered;
    return false;
  }
  int offered = 0;
};

TEST(PerceptionPipeline, CountsDetectionsTheSinkRefuses) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, SceneConfig{});
  RefusingSink sink;
  PerceptionPipeline pipeline(box, PipelineConfig{}, &sink);
  const FrameReport r = pipeline.process(synth.render(0).image, 0, {});
  EXPECT_GT(sink.offered, 0);
  EXPECT_EQ(r.dropped_detections, sink.offered);
  EXPECT_EQ(static_cast<int>(r.detections.size()), sink.offered);
}

}  // namespace
}  // namespace relay::perception

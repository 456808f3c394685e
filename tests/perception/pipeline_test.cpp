#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "relay/perception/overlay.hpp"
#include "relay/perception/perception_pipeline.hpp"
#include "relay/perception/scene_synthesizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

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
  // The overlay marks something: it differs from the frame.
  EXPECT_GT(cv::norm(draw_overlay(synth.render(2).image, last), synth.render(2).image, cv::NORM_L1),
            0.0);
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

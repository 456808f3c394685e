#include "relay/perception/perception_runner.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <stdexcept>

#include "relay/perception/scene_synthesizer.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

using namespace std::chrono_literals;

// Generous: only a bound on how long a broken runner can hang the test, never a speed claim.
constexpr auto kPatience = 60s;

SceneConfig still_scene(double scale = 0.6) {
  SceneConfig scene;
  scene.seed = 3;
  scene.target_scale = scale;
  scene.target_motion_px = 40.0;
  return scene;
}

RunnerConfig light_config() {
  RunnerConfig config;
  // Only what the runner adds matters here: skip motion and obstacle work.
  config.pipeline.detect_motion = false;
  config.pipeline.detect_obstacles = false;
  config.geometry.template_width_mm = 250.0;
  return config;
}

// Owns nothing: the synthesizer outlives the runner in every test.
std::unique_ptr<FrameSource> synthetic(const SceneSynthesizer& synth, int frames) {
  return std::make_unique<SyntheticFrameSource>(synth, frames);
}

TEST(PerceptionRunner, ProcessesEveryFrameAndPublishesTheLatest) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  BoundedDetectionQueue queue;
  PerceptionRunner runner(synthetic(synth, 6), box, light_config(), &queue);
  EXPECT_FALSE(runner.latest().has_value());
  runner.start();
  ASSERT_TRUE(runner.wait_finished(kPatience));
  EXPECT_FALSE(runner.running());
  EXPECT_EQ(runner.error(), "");

  const RunnerStats stats = runner.stats();
  EXPECT_EQ(stats.frames_processed, 6u);
  EXPECT_EQ(stats.frames_recognized, 6u);
  EXPECT_EQ(stats.detections_dropped, 0u);
  EXPECT_GT(stats.fps, 0.0);
  EXPECT_GT(stats.mean_process_ms, 0.0);

  const auto latest = runner.latest();
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->sequence, 6u);
  EXPECT_EQ(latest->observation.frame_seq, 5u);
  ASSERT_TRUE(latest->observation.recognized);
  ASSERT_TRUE(latest->observation.range_mm.has_value());
  EXPECT_EQ(latest->observation.range_source, RangeSource::kTemplateSize);

  // Ground truth of frame 5.
  const cv::Matx33d H = synth.homography(5);
  const cv::Vec3d c = H * cv::Vec3d(box.cols / 2.0, box.rows / 2.0, 1.0);
  const double f = runner.geometry().config().camera.focal_length_px();
  EXPECT_NEAR(latest->observation.bearing_rad, std::atan2(320.0 - c[0] / c[2], f),
              0.3 * CV_PI / 180.0);

  std::vector<Detection> detections;
  queue.drain(detections);
  int targets = 0;
  for (const Detection& d : detections) targets += d.kind == DetectionKind::kTarget ? 1 : 0;
  EXPECT_EQ(targets, 6);
  runner.stop();  // after the end: joins without complaint
}

TEST(PerceptionRunner, SequenceNumbersIncreaseAndWaitersSeeNewerOnes) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  PerceptionRunner runner(synthetic(synth, 5), box, light_config());
  runner.start();
  std::uint64_t last = 0;
  std::uint64_t last_frame = 0;
  int seen = 0;
  while (auto next = runner.wait_for_newer(last, kPatience)) {
    EXPECT_GT(next->sequence, last);
    if (seen > 0) {
      EXPECT_GT(next->observation.frame_seq, last_frame);
    }
    last = next->sequence;
    last_frame = next->observation.frame_seq;
    ++seen;
  }
  EXPECT_GE(seen, 1);
  EXPECT_EQ(last, 5u);
  EXPECT_FALSE(runner.wait_for_newer(last, 10ms).has_value());
}

TEST(PerceptionRunner, StopEndsALongRunEarly) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  RunnerConfig config = light_config();
  config.max_rate_hz = 50.0;
  PerceptionRunner runner(synthetic(synth, 100000), box, config);
  runner.start();
  EXPECT_TRUE(runner.running());
  ASSERT_TRUE(runner.wait_for_newer(0, kPatience).has_value());
  runner.stop();
  EXPECT_FALSE(runner.running());
  const std::uint64_t processed = runner.stats().frames_processed;
  EXPECT_GE(processed, 1u);
  EXPECT_LT(processed, 100000u);
  EXPECT_EQ(runner.latest()->sequence, processed);
}

TEST(PerceptionRunner, MaxFramesLimitsTheRun) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  RunnerConfig config = light_config();
  config.max_frames = 3;
  PerceptionRunner runner(synthetic(synth, 50), box, config);
  runner.start();
  ASSERT_TRUE(runner.wait_finished(kPatience));
  EXPECT_EQ(runner.stats().frames_processed, 3u);
}

TEST(PerceptionRunner, UsesTheDepthImageWhenGiven) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  RunnerConfig config = light_config();
  std::atomic<int> calls{0};
  config.depth_for_frame = [&](std::uint64_t seq) {
    ++calls;
    cv::Mat depth(480, 640, CV_16U, cv::Scalar(3900));
    depth.setTo(cv::Scalar(1000 + 100 * static_cast<int>(seq)),
                synth.render(static_cast<int>(seq)).target_mask);
    return depth;
  };
  PerceptionRunner runner(synthetic(synth, 3), box, config);
  runner.start();
  ASSERT_TRUE(runner.wait_finished(kPatience));
  EXPECT_EQ(calls.load(), 3);
  const auto latest = runner.latest();
  ASSERT_TRUE(latest && latest->observation.range_mm);
  EXPECT_EQ(latest->observation.range_source, RangeSource::kDepth);
  EXPECT_EQ(*latest->observation.range_mm, 1200.0);
}

class RefusingSink final : public DetectionSink {
 public:
  bool offer(const Detection&) noexcept override {
    ++offered;
    return false;
  }
  std::atomic<int> offered{0};
};

TEST(PerceptionRunner, CountsDetectionsTheSinkRefused) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  RefusingSink sink;
  PerceptionRunner runner(synthetic(synth, 2), box, light_config(), &sink);
  runner.start();
  ASSERT_TRUE(runner.wait_finished(kPatience));
  EXPECT_GT(sink.offered.load(), 0);
  EXPECT_EQ(runner.stats().detections_dropped, static_cast<std::uint64_t>(sink.offered.load()));
}

class FailingSource final : public FrameSource {
 public:
  bool read(cv::Mat&) override { throw std::runtime_error("camera unplugged"); }
  std::uint64_t frame_seq() const override { return 0; }
  std::chrono::system_clock::time_point timestamp() const override { return {}; }
  double stream_time_s() const override { return 0.0; }
  std::string describe() const override { return "failing"; }
};

TEST(PerceptionRunner, ASourceErrorEndsTheThreadWithTheReason) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  PerceptionRunner runner(std::make_unique<FailingSource>(), box, light_config());
  runner.start();
  ASSERT_TRUE(runner.wait_finished(kPatience));
  EXPECT_NE(runner.error().find("camera unplugged"), std::string::npos) << runner.error();
  EXPECT_EQ(runner.stats().frames_processed, 0u);
  EXPECT_FALSE(runner.latest().has_value());
}

TEST(PerceptionRunner, RejectsMisuse) {
  RELAY_REQUIRE_SAMPLE("box.png");
  const cv::Mat box = test::load_gray("box.png");
  const SceneSynthesizer synth(box, still_scene());
  EXPECT_THROW(PerceptionRunner(nullptr, box, light_config()), std::invalid_argument);
  RunnerConfig negative = light_config();
  negative.max_rate_hz = -1.0;
  EXPECT_THROW(PerceptionRunner(synthetic(synth, 1), box, negative), std::invalid_argument);
  RunnerConfig bad_camera = light_config();
  bad_camera.geometry.camera.horizontal_fov_deg = 0.0;
  EXPECT_THROW(PerceptionRunner(synthetic(synth, 1), box, bad_camera), std::invalid_argument);
  EXPECT_THROW(PerceptionRunner(synthetic(synth, 1), cv::Mat(), light_config()),
               std::invalid_argument);

  PerceptionRunner never_started(synthetic(synth, 1), box, light_config());
  EXPECT_FALSE(never_started.running());
  EXPECT_FALSE(never_started.wait_finished(1ms));
  never_started.stop();  // nothing to join

  PerceptionRunner twice(synthetic(synth, 1), box, light_config());
  twice.start();
  EXPECT_THROW(twice.start(), std::logic_error);
}

}  // namespace
}  // namespace relay::perception

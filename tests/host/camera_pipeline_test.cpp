#include "relay/host/camera_pipeline.hpp"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <filesystem>

#include "run_until.hpp"
#include "test_database.hpp"

namespace relay::host {
namespace {

const char* kBox = "/usr/share/doc/opencv-doc/examples/data/box.png";

TEST(CameraPipeline, DetectionsReachTheDatabaseAndTheTargetSteersForwardDecisions) {
  if (!std::filesystem::exists(kBox)) GTEST_SKIP() << "opencv-doc sample data not installed";
  testing::TestDatabase database;
  outbox::OutboxOptions oo;
  oo.dsn = database.dsn();
  oo.flush_period = std::chrono::milliseconds(20);
  outbox::Outbox outbox(oo);
  outbox.start();
  CameraConfig config;
  config.source = "synth";
  config.template_image = kBox;
  config.template_width_mm = 1500;  // far enough away that the policy approaches it
  config.max_fps = 50;
  CameraPipeline camera(config, 2, /*last_frame_seq=*/100, outbox);
  camera.start();
  // The camera runs on threads of its own: nothing runs on this io_context, run_until polls.
  boost::asio::io_context idle;
  relay::test::run_until(
      idle, [&] { return camera.counters().recognized >= 5; }, std::chrono::seconds(30));
  ASSERT_GE(camera.counters().recognized, 5u);

  decision::Decision clear;
  clear.mode = MovementMode::kForward;
  clear.speed_mps = 0.2;
  clear.explanation.rule = "paper.d1_clear";
  const fusion::ApproachDecision fused = camera.fuse(clear);
  EXPECT_TRUE(fused.target_used) << fused.text;
  EXPECT_EQ(fused.rule().rfind("fusion.", 0), 0u) << fused.text;

  decision::Decision back = clear;
  back.mode = MovementMode::kBackward;
  back.explanation.rule = "paper.d2_back";
  EXPECT_EQ(camera.fuse(back).decision.mode, MovementMode::kBackward);  // the obstacle wins

  camera.stop();
  outbox.stop();
  db::Connection conn = database.connect();
  db::Result r = conn.exec(
      "SELECT count(*) FILTER (WHERE kind = 'target'), count(*) FILTER (WHERE kind = 'grasp'), "
      "min(frame_seq), count(*) - count(DISTINCT (frame_seq, kind, idx)) "
      "FROM detections WHERE robot_id = 2");
  EXPECT_GE(r.int64(0, 0), 5);
  EXPECT_GE(r.int64(0, 1), 5);
  EXPECT_GT(r.int64(0, 2), 100);  // frame numbers continue after the stored ones
  EXPECT_EQ(r.int64(0, 3), 0);
  EXPECT_EQ(conn.exec("SELECT count(*) FROM detections WHERE kind = 'target' AND "
                      "cardinality(corners) = 8 AND inliers > 0")
                .int64(0, 0),
            r.int64(0, 0));
}

TEST(CameraPipeline, UnreadableTemplateOrSourceIsAUsageError) {
  outbox::OutboxOptions oo;
  oo.dsn = "host=127.0.0.1 port=1";
  outbox::Outbox outbox(oo);
  CameraConfig config;
  config.source = "synth";
  config.template_image = "/nonexistent/template.png";
  EXPECT_THROW(CameraPipeline(config, 1, 0, outbox), std::runtime_error);
  config.template_image = kBox;
  config.source = "/nonexistent/video.avi";
  if (std::filesystem::exists(kBox)) {
    EXPECT_THROW(CameraPipeline(config, 1, 0, outbox), std::runtime_error);
  }
}

}  // namespace
}  // namespace relay::host

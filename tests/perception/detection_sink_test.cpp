#include "relay/perception/detection_sink.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace relay::perception {
namespace {

Detection detection(std::uint64_t seq) {
  Detection d;
  d.frame_seq = seq;
  d.kind = DetectionKind::kObstacle;
  return d;
}

TEST(BoundedDetectionQueue, KeepsOrderAndDropsOldestWhenFull) {
  BoundedDetectionQueue queue(3);
  for (std::uint64_t i = 0; i < 3; ++i) EXPECT_TRUE(queue.offer(detection(i)));
  EXPECT_FALSE(queue.offer(detection(3)));
  EXPECT_EQ(queue.size(), 3u);
  EXPECT_EQ(queue.dropped(), 1u);
  std::vector<Detection> out;
  EXPECT_EQ(queue.drain(out), 3u);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].frame_seq, 1u);
  EXPECT_EQ(out[2].frame_seq, 3u);
  EXPECT_EQ(queue.size(), 0u);
}

TEST(Detection, KindRoundTripsThroughText) {
  for (DetectionKind k : {DetectionKind::kTarget, DetectionKind::kMoving, DetectionKind::kObstacle,
                          DetectionKind::kGrasp}) {
    EXPECT_EQ(parse_detection_kind(to_string(k)), k);
  }
  EXPECT_FALSE(parse_detection_kind("person").has_value());
}

TEST(Detection, SerializesToJson) {
  Detection d = detection(42);
  d.kind = DetectionKind::kTarget;
  d.x_px = 1;
  d.w_px = 30;
  d.corners[2] = PointPx{5.5f, 6.5f};
  d.inliers = 17;
  d.time = std::chrono::system_clock::time_point(std::chrono::seconds(3));
  const nlohmann::json j = d;
  EXPECT_EQ(j.at("frame_seq"), 42);
  EXPECT_EQ(j.at("kind"), "target");
  EXPECT_EQ(j.at("w_px"), 30);
  EXPECT_EQ(j.at("inliers"), 17);
  EXPECT_EQ(j.at("time_ns"), 3000000000LL);
  EXPECT_FLOAT_EQ(j.at("corners_px")[2][0].get<float>(), 5.5f);
}

}  // namespace
}  // namespace relay::perception

#include "relay/perception/frame_source.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "relay/perception/video_capture_source.hpp"
#include "sample_data.hpp"

namespace relay::perception {
namespace {

TEST(VideoCaptureSource, ReadsVideoFileWithSequenceAndTimes) {
  RELAY_REQUIRE_SAMPLE("vtest.avi");
  auto source = open_frame_source(test::sample_path("vtest.avi"));
  cv::Mat frame;
  double last_time = -1.0;
  auto last_stamp = std::chrono::system_clock::time_point{};
  for (std::uint64_t i = 0; i < 5; ++i) {
    ASSERT_TRUE(source->read(frame));
    EXPECT_EQ(frame.type(), CV_8UC3);
    EXPECT_EQ(source->frame_seq(), i);
    EXPECT_GT(source->stream_time_s(), last_time);
    EXPECT_GE(source->timestamp(), last_stamp);
    last_time = source->stream_time_s();
    last_stamp = source->timestamp();
  }
  EXPECT_NE(source->describe().find("vtest.avi"), std::string::npos);
}

TEST(VideoCaptureSource, ReadsImageSequenceUntilItEnds) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("relay_perception_seq_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (int i = 0; i < 3; ++i) {
    cv::Mat img(48, 64, CV_8U, cv::Scalar(40 * (i + 1)));
    char name[32];
    std::snprintf(name, sizeof(name), "img_%04d.png", i);
    ASSERT_TRUE(cv::imwrite((dir / name).string(), img));
  }
  auto source = open_frame_source((dir / "img_%04d.png").string());
  cv::Mat frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(source->read(frame)) << "frame " << i;
    EXPECT_EQ(frame.type(), CV_8UC3);  // gray files come out as BGR like camera frames
    EXPECT_EQ(frame.at<cv::Vec3b>(0, 0)[0], 40 * (i + 1));
    EXPECT_EQ(source->frame_seq(), static_cast<std::uint64_t>(i));
  }
  EXPECT_FALSE(source->read(frame));
  EXPECT_TRUE(frame.empty());
  std::filesystem::remove_all(dir);
}

TEST(VideoCaptureSource, UnopenableSourcesThrowWithTheirName) {
  try {
    open_frame_source("/nonexistent/relay_video.avi");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/relay_video.avi"), std::string::npos);
  }
  EXPECT_THROW(open_frame_source("/dev/video987"), std::runtime_error);
  EXPECT_THROW(open_frame_source("/nonexistent/img_%04d.png"), std::runtime_error);
  EXPECT_THROW(VideoCaptureSource::open_image_sequence("/tmp/no_pattern.png"), std::runtime_error);
}

}  // namespace
}  // namespace relay::perception

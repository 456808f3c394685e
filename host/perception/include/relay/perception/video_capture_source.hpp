#pragma once

// FrameSource over cv::VideoCapture: V4L2 devices, video files and image sequences.
#include <opencv2/videoio.hpp>

#include "relay/perception/frame_source.hpp"

namespace relay::perception {

class VideoCaptureSource final : public FrameSource {
 public:
  enum class Kind { kDevice, kVideoFile, kImageSequence };

  // Requests frame_size from a device (drivers may pick the nearest mode); 0 x 0 keeps the
  // driver default.
  static std::unique_ptr<VideoCaptureSource> open_device(const std::string& device_path,
                                                         cv::Size frame_size = {640, 480});
  static std::unique_ptr<VideoCaptureSource> open_video_file(const std::string& path);
  static std::unique_ptr<VideoCaptureSource> open_image_sequence(const std::string& pattern);

  bool read(cv::Mat& frame) override;
  std::uint64_t frame_seq() const override { return seq_; }
  std::chrono::system_clock::time_point timestamp() const override { return stamp_; }
  double stream_time_s() const override { return stream_time_s_; }
  std::string describe() const override;

  Kind kind() const { return kind_; }

 private:
  VideoCaptureSource(Kind kind, std::string name, cv::VideoCapture capture);

  Kind kind_;
  std::string name_;
  cv::VideoCapture capture_;
  std::chrono::steady_clock::time_point opened_at_;
  std::uint64_t seq_ = 0;
  std::uint64_t frames_read_ = 0;
  std::chrono::system_clock::time_point stamp_{};
  double stream_time_s_ = 0.0;
};

}  // namespace relay::perception

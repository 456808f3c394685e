#pragma once

// A stream of camera frames with sequence numbers and capture times.
#include <chrono>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace relay::perception {

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // Reads the next frame (BGR, CV_8UC3). Returns false at the end of the stream or when the
  // device stops delivering; `frame` is then left empty.
  virtual bool read(cv::Mat& frame) = 0;

  // Of the last frame read: 0 for the first frame, +1 per frame.
  virtual std::uint64_t frame_seq() const = 0;
  // Wall-clock time at which the last frame was obtained.
  virtual std::chrono::system_clock::time_point timestamp() const = 0;
  // Position of the last frame within its stream (media time for files, time since open for
  // devices).
  virtual double stream_time_s() const = 0;

  virtual std::string describe() const = 0;
};

// "/dev/videoN" opens a V4L2 device (a Kinect v1 RGB stream appears as one), a name containing
// '%' an image sequence (printf pattern, e.g. "frames/img_%04d.png"), anything else a video file.
// Throws std::runtime_error naming the source when it cannot be opened.
std::unique_ptr<FrameSource> open_frame_source(const std::string& uri);

}  // namespace relay::perception

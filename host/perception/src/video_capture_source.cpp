#include "relay/perception/video_capture_source.hpp"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::perception {

VideoCaptureSource::VideoCaptureSource(Kind kind, std::string name, cv::VideoCapture capture)
    : kind_(kind),
      name_(std::move(name)),
      capture_(std::move(capture)),
      opened_at_(std::chrono::steady_clock::now()) {}

std::unique_ptr<VideoCaptureSource> VideoCaptureSource::open_device(const std::string& device_path,
                                                                    cv::Size frame_size) {
  cv::VideoCapture capture;
  if (!capture.open(device_path, cv::CAP_V4L2) || !capture.isOpened()) {
    throw std::runtime_error("cannot open V4L2 device '" + device_path + "'");
  }
  if (frame_size.width > 0 && frame_size.height > 0) {
    capture.set(cv::CAP_PROP_FRAME_WIDTH, frame_size.width);
    capture.set(cv::CAP_PROP_FRAME_HEIGHT, frame_size.height);
  }
  return std::unique_ptr<VideoCaptureSource>(
      new VideoCaptureSource(Kind::kDevice, device_path, std::move(capture)));
}

std::unique_ptr<VideoCaptureSource> VideoCaptureSource::open_video_file(const std::string& path) {
  cv::VideoCapture capture;
  if (!capture.open(path, cv::CAP_ANY) || !capture.isOpened()) {
    throw std::runtime_error("cannot open video file '" + path + "'");
  }
  return std::unique_ptr<VideoCaptureSource>(
      new VideoCaptureSource(Kind::kVideoFile, path, std::move(capture)));
}

std::unique_ptr<VideoCaptureSource> VideoCaptureSource::open_image_sequence(
    const std::string& pattern) {
  if (pattern.find('%') == std::string::npos) {
    throw std::runtime_error("image sequence pattern '" + pattern +
                             "' has no printf field such as %04d");
  }
  cv::VideoCapture capture;
  if (!capture.open(pattern, cv::CAP_IMAGES) || !capture.isOpened()) {
    throw std::runtime_error("cannot open image sequence '" + pattern + "'");
  }
  return std::unique_ptr<VideoCaptureSource>(
      new VideoCaptureSource(Kind::kImageSequence, pattern, std::move(capture)));
}

bool VideoCaptureSource::read(cv::Mat& frame) {
  cv::Mat raw;
  if (!capture_.read(raw) || raw.empty()) {
    frame.release();
    return false;
  }
  if (raw.channels() == 1) {
    cv::cvtColor(raw, frame, cv::COLOR_GRAY2BGR);
  } else if (raw.channels() == 4) {
    cv::cvtColor(raw, frame, cv::COLOR_BGRA2BGR);
  } else {
    frame = raw;
  }
  stamp_ = std::chrono::system_clock::now();
  if (kind_ == Kind::kDevice) {
    stream_time_s_ =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - opened_at_).count();
  } else {
    stream_time_s_ = capture_.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
  }
  seq_ = frames_read_++;
  return true;
}

std::string VideoCaptureSource::describe() const {
  switch (kind_) {
    case Kind::kDevice:
      return "v4l2:" + name_;
    case Kind::kVideoFile:
      return "file:" + name_;
    case Kind::kImageSequence:
      return "images:" + name_;
  }
  return name_;
}

std::unique_ptr<FrameSource> open_frame_source(const std::string& uri) {
  if (uri.rfind("/dev/video", 0) == 0) return VideoCaptureSource::open_device(uri);
  if (uri.find('%') != std::string::npos) return VideoCaptureSource::open_image_sequence(uri);
  return VideoCaptureSource::open_video_file(uri);
}

}  // namespace relay::perception

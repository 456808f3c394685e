#pragma once

// Where detections leave the perception library. The database layer implements DetectionSink;
// perception depends on nothing beyond this interface.
#include <cstddef>
#include <deque>
#include <mutex>
#include <vector>

#include "relay/perception/detection.hpp"

namespace relay::perception {

class DetectionSink {
 public:
  virtual ~DetectionSink() = default;
  // Called from the perception thread once per detection. Must not block (no I/O, no waiting on
  // a slow consumer); return false when the detection had to be dropped.
  virtual bool offer(const Detection& detection) noexcept = 0;
};

// Bounded hand-off between the perception thread and a slower consumer (e.g. a thread writing
// rows): offer() never waits for the consumer's work (the lock only covers a copy) and drops the
// oldest entry when full, because the newest frame is the one that matters for control.
class BoundedDetectionQueue final : public DetectionSink {
 public:
  explicit BoundedDetectionQueue(std::size_t capacity = 1024);

  bool offer(const Detection& detection) noexcept override;
  // Moves everything queued into out (appending); returns how many were moved.
  std::size_t drain(std::vector<Detection>& out);

  std::size_t size() const;
  std::size_t dropped() const;

 private:
  mutable std::mutex mutex_;
  std::deque<Detection> queue_;
  std::size_t capacity_;
  std::size_t dropped_ = 0;
};

}  // namespace relay::perception

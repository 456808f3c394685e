#include "relay/perception/detection_sink.hpp"

#include <new>

namespace relay::perception {

BoundedDetectionQueue::BoundedDetectionQueue(std::size_t capacity)
    : capacity_(capacity == 0 ? 1 : capacity) {}

bool BoundedDetectionQueue::offer(const Detection& detection) noexcept {
  std::lock_guard lock(mutex_);
  bool kept_all = true;
  if (queue_.size() >= capacity_) {
    queue_.pop_front();
    ++dropped_;
    kept_all = false;
  }
  try {
    queue_.push_back(detection);
  } catch (const std::bad_alloc&) {
    ++dropped_;
    return false;
  }
  return kept_all;
}

std::size_t BoundedDetectionQueue::drain(std::vector<Detection>& out) {
  std::lock_guard lock(mutex_);
  const std::size_t n = queue_.size();
  out.insert(out.end(), queue_.begin(), queue_.end());
  queue_.clear();
  return n;
}

std::size_t BoundedDetectionQueue::size() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

std::size_t BoundedDetectionQueue::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

}  // namespace relay::perception

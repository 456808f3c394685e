#pragma once

#include <cstdio>
#include <filesystem>

#include "relay/can/can_frame.hpp"

namespace relay::sim_drive {

// The frames the simulated drives received, one CSV line each, stamped with the host's wall
// clock in microseconds when the frame arrived: "host_time_us,cob_id,dlc,data" with cob_id and
// data in hex. Every line is flushed at once, so a benchmark can read the file while the
// simulator runs and a killed simulator loses nothing it logged. Wall-clock time so another
// process on the same host can set its own timestamps beside these.
class FrameLog {
 public:
  // Throws std::runtime_error when the file cannot be created.
  explicit FrameLog(const std::filesystem::path& path);
  ~FrameLog();
  FrameLog(const FrameLog&) = delete;
  FrameLog& operator=(const FrameLog&) = delete;

  void write(const can::CanFrame& frame);

 private:
  std::FILE* file_ = nullptr;
};

}  // namespace relay::sim_drive

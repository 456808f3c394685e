#include "relay/sim_drive/frame_log.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace relay::sim_drive {

FrameLog::FrameLog(const std::filesystem::path& path) : file_(std::fopen(path.c_str(), "w")) {
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create frame log " + path.string() + ": " +
                             std::strerror(errno));
  }
  std::fputs("host_time_us,cob_id,dlc,data\n", file_);
  std::fflush(file_);
}

FrameLog::~FrameLog() {
  if (file_ != nullptr) std::fclose(file_);
}

void FrameLog::write(const can::CanFrame& frame) {
  const auto now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  char data[2 * 8 + 1] = {};
  if (frame.remote) {
    data[0] = 'R';  // a remote frame carries no data, only its length
  } else {
    for (std::size_t i = 0; i < frame.dlc && i < frame.data.size(); ++i) {
      std::snprintf(data + 2 * i, 3, "%02X", frame.data[i]);
    }
  }
  std::fprintf(file_, "%lld,%X,%u,%s\n", static_cast<long long>(now_us), frame.id,
               static_cast<unsigned>(frame.dlc), data);
  std::fflush(file_);
}

}  // namespace relay::sim_drive

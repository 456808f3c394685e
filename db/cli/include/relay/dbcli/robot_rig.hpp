#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "relay/cli/child_process.hpp"

namespace relay::dbcli {

// What the latency benchmark runs a robot with: the real relay-lower on relay-sim-drive (four
// CiA 402 drives behind an SLCAN adapter on a pseudo-terminal, stamping every frame they receive
// in a frame log), relay-lower trusting exactly the benchmark's public key.
struct RobotRigOptions {
  std::filesystem::path lower_bin;
  std::filesystem::path sim_bin;
  std::filesystem::path work;  // pty, config, logs and frame log go here
  std::string name;            // distinguishes the files of several runs: notify, poll, backlog
  std::int32_t robot_id = 0;
  std::string robot_dsn;              // the robot's own login
  std::filesystem::path trusted_key;  // KEY_ID.pub
  bool notify = true;
  // A command both programs run under, their arguments after it: e.g. {"/usr/sbin/ip", "netns",
  // "exec", "NS"} places them in network namespace NS (ip execs the program in place, so the
  // pid stays the program's). Empty: run them directly.
  std::vector<std::string> wrapper = {};
};

class RobotRig {
 public:
  // Starts both and waits until relay-lower has its drives enabled and has read its last seq;
  // throws std::runtime_error naming the log otherwise.
  explicit RobotRig(const RobotRigOptions& options);
  RobotRig(const RobotRig&) = delete;
  RobotRig& operator=(const RobotRig&) = delete;

  const std::filesystem::path& frame_log() const { return frame_log_; }
  const std::filesystem::path& lower_log() const { return lower_->log_file(); }
  // relay-lower first, so its last frames reach a simulator that is still there. Throws when
  // relay-lower did not exit 0.
  void stop();

 private:
  std::filesystem::path frame_log_;
  std::optional<cli::ChildProcess> sim_;
  std::optional<cli::ChildProcess> lower_;
};

}  // namespace relay::dbcli

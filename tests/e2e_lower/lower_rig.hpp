#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "command_issuer.hpp"
#include "relay/cli/child_process.hpp"
#include "relay/command.hpp"
#include "relay/db/connection.hpp"
#include "relay/signing/key_files.hpp"
#include "target_frames.hpp"

namespace relay::e2e {

using cli::ChildProcess;

// What every end-to-end test drives: robot 1, and the generous deadlines its waits fail at
// (an ack normally lands in milliseconds, the wheels in a few hundred).
inline constexpr std::int32_t kRobot = 1;
inline constexpr std::chrono::milliseconds kAckLimit{8000};
inline constexpr std::chrono::milliseconds kWheelLimit{8000};
inline constexpr std::array<double, 4> kStopped{0.0, 0.0, 0.0, 0.0};

// The robot's lower computer on one machine: relay-sim-drive emulating the USB-CAN adapter on
// a pseudo-terminal in a private directory (logging every frame the drives receive), and
// relay-lower on that adapter and a database. The rig is the host too: it makes a signing key
// pair in its directory, lists the public key in relay-lower's configuration, and issues
// commands signed with it through reserve_command_seq/issue_command.
class LowerRig {
 public:
  static constexpr const char* kKeyId = "rig-host";

  explicit LowerRig(std::string dsn, std::int32_t robot_id = 1);
  LowerRig(const LowerRig&) = delete;
  LowerRig& operator=(const LowerRig&) = delete;
  ~LowerRig();

  // Starts the simulator and waits until its pseudo-terminal exists. Throws on failure.
  ChildProcess& start_simulator(const std::vector<std::string>& extra_args = {});
  // Starts relay-lower on the simulator's adapter with the rig's configuration and waits until
  // the drives are enabled and the database is connected. Throws with relay-lower's output on
  // failure.
  ChildProcess& start_lower(const std::vector<std::string>& extra_args = {});
  // relay-lower's configuration file (JSON), written at once; by default it trusts the rig's
  // key: {"signing": {"trusted_keys": ["keys/rig-host.pub"]}}.
  void set_config(const std::string& json);
  std::filesystem::path config_path() const { return dir_ / "relay-lower.json"; }

  // Signed commands, as the host issues them.
  const CommandIssuer& issuer() const { return issuer_; }
  std::int64_t issue_mode(db::Connection& conn, std::string_view mode,
                          std::optional<double> speed_mps, std::chrono::milliseconds ttl) const {
    return issuer_.issue_mode(conn, robot_id_, mode, speed_mps, ttl);
  }
  const signing::KeyPair& key_pair() const { return *key_pair_; }
  std::filesystem::path frame_log() const { return dir_ / "frames.csv"; }
  std::vector<TargetFrame> target_frames() const { return read_target_frames(frame_log()); }
  // SIGTERM and wait; returns the exit code. The process's output stays readable.
  int stop_lower();

  ChildProcess* simulator() { return simulator_.get(); }
  ChildProcess* lower() { return lower_.get(); }
  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path slcan_path() const { return dir_ / "slcan"; }

 private:
  std::string dsn_;
  std::int32_t robot_id_;
  std::filesystem::path dir_;
  std::unique_ptr<signing::KeyPair> key_pair_;
  CommandIssuer issuer_;
  int lower_runs_ = 0;
  std::unique_ptr<ChildProcess> simulator_;
  std::unique_ptr<ChildProcess> lower_;
};

struct AckView {
  std::string status;
  std::string reason;
};

struct WheelFeedback {
  double velocity_rpm = 0.0;
  std::optional<double> target_rpm;
  TimePoint time{};
};

// Latest fault-free feedback per wheel (index = wheel - 1) recorded at or after `since`.
using WheelState = std::array<std::optional<WheelFeedback>, 4>;

std::optional<AckView> ack_of(db::Connection& conn, std::int32_t robot_id, std::int64_t seq);
std::optional<AckView> wait_for_ack(db::Connection& conn, std::int32_t robot_id, std::int64_t seq,
                                    std::chrono::milliseconds limit);
WheelState latest_feedback(db::Connection& conn, std::int32_t robot_id, TimePoint since);

// Waits until the latest feedback of every wheel in `wheels` (1..4) is within tolerance_rpm of
// expected_rpm[wheel - 1]; returns the last state seen either way.
struct WheelWait {
  bool reached = false;
  WheelState last;
  std::string describe() const;
};
WheelWait wait_for_wheels(db::Connection& conn, std::int32_t robot_id,
                          const std::array<double, 4>& expected_rpm, double tolerance_rpm,
                          TimePoint since, std::chrono::milliseconds limit,
                          const std::vector<int>& wheels = {1, 2, 3, 4});

TimePoint now();

}  // namespace relay::e2e

#pragma once

#include <filesystem>
#include <string>

#include "relay/dbcli/robot_rig.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::dbcli {

// relay-db bench latency --backlog N: a robot facing a backlog. Each round commits N signed
// forward rows in one transaction and then a signed stop, and measures (a) the stop's commit to
// every drive having received a zero target at the adapter and (b) the stop's commit to each of
// the N + 1 rows having its one ack. Targets (issue 10, N = 10,000): (a) at most 150 ms, (b) at
// most 2 s.
struct BacklogOptions {
  int backlog = 10000;
  int rounds = 5;
  std::string writer_dsn;  // a host login
  const signing::CommandSigner* signer = nullptr;
  RobotRigOptions rig;
  std::filesystem::path out_dir;  // backlog.csv, backlog.png
};

// Prints the figures and writes the files. Throws std::runtime_error when a round cannot be
// measured or the robot did something unsafe: the stop not executed, a row not acked within
// 30 s, or a nonzero wheel target after the stop.
void run_backlog_bench(const BacklogOptions& options);

}  // namespace relay::dbcli

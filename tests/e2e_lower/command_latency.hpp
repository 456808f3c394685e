#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "command_issuer.hpp"
#include "relay/db/connection.hpp"

namespace relay::e2e {

struct CommandLatencyOptions {
  std::int32_t robot_id = 1;
  const CommandIssuer* issuer = nullptr;  // required: how the commands are signed and issued
  int count = 50;
  // One command per period; the next one waits for the previous ack as well, so each command
  // is alone in its poll and none is superseded (the figure is per command, not per batch).
  std::chrono::milliseconds period{150};
  std::chrono::milliseconds ttl{2000};
  std::chrono::milliseconds ack_timeout{5000};
  double speed_mps = 0.1;
};

// One command's way from the inserting transaction's COMMIT to the robot. The commit time is
// taken by the caller right after COMMIT returns; received_at and executed_at are the robot's
// clock, so both must run on one host (or on synchronised clocks) for the first two figures.
struct CommandLatencySample {
  std::int64_t seq = 0;
  std::string status;  // the ack status, "" when no ack arrived within ack_timeout
  double commit_to_received_ms = 0.0;
  std::optional<double> commit_to_executed_ms;
  // command_latency.execute_latency_ms: from issued_at (inside the inserting transaction).
  std::optional<double> issued_to_executed_ms;
};

// Issues options.count mode commands (alternating forward/backward so every one changes the
// targets sent on the bus) one by one, each in its own committed transaction, and reads back
// what the robot acked. Rows are parameters; nothing is spliced into SQL.
std::vector<CommandLatencySample> measure_command_latency(db::Connection& conn,
                                                          const CommandLatencyOptions& options);

// "commit->executed p50 1.9 ms p99 4.2 ms max 5.0 ms (n=50); ..." for a test log or a
// benchmark: relay::percentile's figures (interpolated between closest ranks; nan with no
// samples).
std::string summarize_latency(const std::vector<CommandLatencySample>& samples);

}  // namespace relay::e2e

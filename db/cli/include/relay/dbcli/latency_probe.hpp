#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "relay/db/command_sql.hpp"
#include "relay/db/connection.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::dbcli {

using db::kCommandsChannel;
inline constexpr const char* kLowerFetchSql = db::kFetchCommandsSql;

// The rule the benchmark's commands carry, so history queries can leave them out.
inline constexpr const char* kProbeRule = "latency probe";

// Microseconds since the epoch on the host's wall clock: the one clock the benchmark, the
// simulated drives' frame log and the database share on one host.
std::int64_t wall_clock_us();

// Moves the calling thread (only it) into the network namespace `name` (/run/netns/NAME, as
// `ip netns add` makes it): sockets it opens from then on, and threads and processes it starts,
// are in that namespace; sockets opened before keep theirs. Needs CAP_SYS_ADMIN; throws
// std::runtime_error naming the namespace otherwise.
void enter_network_namespace(const std::string& name);

// The highest seq the robot has in the commands table (0 for a new robot).
std::int64_t last_stored_seq(db::Connection& conn, std::int32_t robot_id);

struct ProbeCommit {
  std::int64_t seq = 0;
  std::int64_t commit_us = 0;  // the wall-clock moment COMMIT returned
};

// Issues one signed mode command in its own transaction, as the host does (reserve the seq,
// sign, issue_command, commit). Even `index` drives forward, odd backward, so every command
// changes every wheel's target.
ProbeCommit issue_probe_command(db::Connection& conn, const signing::CommandSigner& signer,
                                std::int32_t robot_id, int index, std::chrono::milliseconds ttl);

}  // namespace relay::dbcli

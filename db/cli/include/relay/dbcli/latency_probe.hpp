#pragma once

#include <chrono>
#include <cstdint>

#include "relay/db/command_sql.hpp"
#include "relay/db/connection.hpp"

namespace relay::dbcli {

using db::kCommandsChannel;
inline constexpr const char* kLowerFetchSql = db::kFetchCommandsSql;

// Microseconds since the epoch on the host's wall clock: the one clock the benchmark, the
// simulated drives' frame log and the database share on one host.
std::int64_t wall_clock_us();

// One past the highest seq the robot has in the commands table (1 for a new robot), so a
// benchmark run continues the robot's history instead of colliding with it.
std::int64_t next_free_seq(db::Connection& conn, std::int32_t robot_id);

// Inserts one mode command in its own transaction and returns the wall-clock moment COMMIT
// returned. Even `index` drives forward, odd backward, so every command changes every wheel's
// target. The command's rule says it is a latency probe, so history queries can leave it out.
std::int64_t insert_probe_command(db::Connection& conn, std::int32_t robot_id, std::int64_t seq,
                                  int index, std::chrono::milliseconds ttl);

}  // namespace relay::dbcli

#pragma once

// The statements of the command relay that more than one program runs: the robot's fetch
// (relay-lower) and the benchmark that measures it against bare libpq must be the same query.

namespace relay::db {

// The channel the commands table NOTIFYs after each committed insert; the payload is the
// robot id (schema/001_core.sql).
inline constexpr const char* kCommandsChannel = "relay_commands";

// The commands of robot $1 after seq $2, oldest first, at most $3. Times travel as integer
// microseconds since the epoch: exact and cheap to parse. The last column is the database's
// clock at the fetch, which the robot judges expiry and future dates by.
inline constexpr const char* kFetchCommandsSql =
    "SELECT seq, (extract(epoch FROM issued_at) * 1000000)::bigint, "
    "(extract(epoch FROM expires_at) * 1000000)::bigint, kind, coalesce(mode, ''), "
    "speed_mps, vx_mps, vy_mps, wz_radps, coalesce(rule, ''), "
    "(extract(epoch FROM clock_timestamp()) * 1000000)::bigint "
    "FROM commands WHERE robot_id = $1 AND seq > $2 ORDER BY seq LIMIT $3";

}  // namespace relay::db

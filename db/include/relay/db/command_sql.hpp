#pragma once

// The statements of the command relay that more than one program runs: the robot's fetch
// (relay-lower) and the benchmark that measures it against bare libpq must be the same query.

namespace relay::db {

// The channel the commands table NOTIFYs after each committed insert; the payload is the
// robot id (schema/001_core.sql). Any session can NOTIFY any channel, so a notification only
// ever makes the robot poll sooner; what it reads is judged row by row.
inline constexpr const char* kCommandsChannel = "relay_commands";

// The commands of robot $1 after seq $2, NEWEST first, at most $3, skipping the seq ranges
// [$4[i], $5[i]] (bigint arrays) the robot has already handled above $2. Nothing here can fail
// on a row's contents: times travel as the text of their epoch in microseconds (numeric, so an
// infinite or out-of-range time arrives as text the robot refuses instead of an error that would
// stall every poll), and text columns are cut one character past the longest the robot accepts,
// so no row can be too large to fetch. Columns: seq, issued_at_us, expires_at_us, kind, mode,
// speed_mps, vx_mps, vy_mps, wz_radps, rule, key_id, signature (hex of at most its first 65
// bytes: encode() does not depend on the session's bytea_output, which a role setting could
// change), and the database's clock at the fetch (microseconds), which the robot judges expiry
// and future dates by.
inline constexpr const char* kFetchCommandsSql =
    "SELECT seq, trunc(extract(epoch FROM issued_at) * 1000000)::text, "
    "trunc(extract(epoch FROM expires_at) * 1000000)::text, left(kind, 33), "
    "left(coalesce(mode, ''), 33), speed_mps, vx_mps, vy_mps, wz_radps, "
    "left(coalesce(rule, ''), 201), left(coalesce(key_id, ''), 65), "
    "encode(substring(signature FROM 1 FOR 65), 'hex'), "
    "trunc(extract(epoch FROM clock_timestamp()) * 1000000)::text "
    "FROM commands WHERE robot_id = $1 AND seq > $2 AND NOT EXISTS (SELECT 1 FROM "
    "unnest($4::bigint[], $5::bigint[]) AS h(lo, hi) WHERE seq BETWEEN h.lo AND h.hi) "
    "ORDER BY seq DESC LIMIT $3";

}  // namespace relay::db

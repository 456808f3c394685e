#pragma once

// The statements the cell's two programs run against the arm tables (schema/016, 017): the
// camera host issuing commands, and the arm's lower computer (relay-arm) fetching, acking and
// reporting. The tests run exactly these, so they are what relay-arm and the host can copy;
// they belong in relay::db beside command_sql.hpp once those programs exist.

namespace relay::arm_sql {

// The host: issue_arm_command() with every field a parameter, inside a transaction that
// reserved $2 with reserve_arm_command_seq($1, count) ($2 NULL: the next seq, reserved here).
// Times travel as integer microseconds since the epoch and become timestamptz by integer
// interval arithmetic in the server, exactly the values that were signed; the signature as
// bytea hex text ('\x...'), NULL with a NULL key id when unsigned. Returns the seq, or the
// stored seq when ($14 host_run, $15 host_ref) is already there.
inline constexpr const char* kIssueArmCommandSql =
    "SELECT issue_arm_command($1::integer, $2::bigint, "
    "'epoch'::timestamptz + $3::bigint * interval '1 microsecond', "
    "'epoch'::timestamptz + $4::bigint * interval '1 microsecond', "
    "$5::float8, $6::float8, $7::float8, $8::text, "
    "'epoch'::timestamptz + $9::bigint * interval '1 microsecond', "
    "$10::bigint, $11::text, $12::text, $13::bytea, $14::bigint, $15::bigint)";

inline constexpr const char* kReserveArmSeqsSql =
    "SELECT reserve_arm_command_seq($1::integer, $2::integer)";

// relay-arm, after `SET extra_float_digits = 3` (every float8 as its exact shortest text, so the
// targets it verifies are the bits the host signed): the last seq it handled, at start.
inline constexpr const char* kArmLastHandledSeqSql =
    "SELECT coalesce(max(seq), 0) FROM arm_command_acks WHERE arm_id = $1::integer";

// Its own commands after seq $2 not yet acked, OLDEST first (a schedule of timed moves, not a
// set-point: the newest does not replace the others), at most $3. Columns: seq, issued_at_us,
// expires_at_us, base_deg, shoulder_deg, elbow_deg, gripper, at_pick_time_us, part_id (NULL:
// none), rule, key_id ('' when unsigned), signature hex ('' when unsigned), and the database's
// clock at the fetch (microseconds), which the arm judges leases by. Row security returns only
// the login's own arm whatever $1 says.
inline constexpr const char* kArmFetchSql =
    "SELECT c.seq, (extract(epoch FROM c.issued_at) * 1000000)::bigint, "
    "(extract(epoch FROM c.expires_at) * 1000000)::bigint, c.base_deg, c.shoulder_deg, "
    "c.elbow_deg, c.gripper, (extract(epoch FROM c.at_pick_time) * 1000000)::bigint, "
    "c.part_id, c.rule, coalesce(c.key_id, ''), coalesce(encode(c.signature, 'hex'), ''), "
    "(extract(epoch FROM clock_timestamp()) * 1000000)::bigint "
    "FROM arm_commands c WHERE c.arm_id = $1::integer AND c.seq > $2::bigint "
    "AND NOT EXISTS (SELECT 1 FROM arm_command_acks a WHERE a.arm_id = c.arm_id "
    "AND a.seq = c.seq) ORDER BY c.seq LIMIT $3::integer";

// One ack: $3 status executed | rejected (with a reason) | superseded | expired, $5 pick
// outcome picked | missed | NULL (not a pick, or the arm cannot tell), $6 received_at, $7
// executed_at (set exactly when executed). A repeat after a lost commit reply stores nothing.
inline constexpr const char* kArmAckSql =
    "INSERT INTO arm_command_acks (arm_id, seq, status, reason, pick_outcome, received_at, "
    "executed_at) VALUES ($1::integer, $2::bigint, $3::text, $4::text, $5::text, "
    "$6::timestamptz, $7::timestamptz) ON CONFLICT DO NOTHING";

// Every unacked command of the arm strictly between seqs $2 and $3 acked superseded, with
// reason $4, received at $5.
inline constexpr const char* kArmSupersedeSql =
    "INSERT INTO arm_command_acks (arm_id, seq, status, reason, received_at) "
    "SELECT arm_id, seq, 'superseded', $4::text, $5::timestamptz FROM arm_commands "
    "WHERE arm_id = $1::integer AND seq > $2::bigint AND seq < $3::bigint ON CONFLICT DO NOTHING";

inline constexpr const char* kArmEventSql =
    "INSERT INTO arm_events (arm_id, \"time\", event, detail) "
    "VALUES ($1::integer, $2::timestamptz, $3::text, $4::text) ON CONFLICT DO NOTHING";

// The channel to LISTEN on: relay_arm_commands_<arm id>, payload the arm id.
inline constexpr const char* kArmChannelSql = "SELECT arm_commands_channel($1::integer)";

}  // namespace relay::arm_sql

#pragma once

#include <cstdint>
#include <optional>

#include "relay/db/connection.hpp"
#include "relay/db/params.hpp"
#include "relay/command.hpp"

namespace relay::db {

// How every writer stores a command since writers may no longer INSERT into commands
// (schema/006): inside one transaction of the caller's, reserve a block of seqs for the robot
// (its sequence row stays locked until the caller commits, so commands commit in seq order
// whatever other writers do), give each command its seq, sign the as_stored form (the caller
// does, with relay::signing), and store it with issue_command(). The host's outbox, relay-db and
// the tests all go through here, so what is stored is what was signed.

// issue_command() with every field a parameter. Times travel as integer microseconds and become
// timestamptz by integer interval arithmetic in the server: exactly the values that were signed.
inline constexpr const char* kIssueCommandSql =
    "SELECT issue_command($1::integer, $2::bigint, "
    "'epoch'::timestamptz + $3::bigint * interval '1 microsecond', "
    "'epoch'::timestamptz + $4::bigint * interval '1 microsecond', $5::text, $6::text, "
    "$7::float8, $8::float8, $9::float8, $10::float8, $11::text, $12::text, $13::bytea, "
    "$14::bigint, $15::bigint)";

// reserve_command_seq(robot, count): the first seq of the block.
std::int64_t reserve_command_seqs(Connection& conn, std::int32_t robot_id, std::int32_t count);

// kIssueCommandSql's parameters for a command in stored form (seq set): NaN or absent numbers,
// an empty mode or rule, and an unsigned command's key id and signature go as NULL (the robot
// reads NULL as NaN or empty); the signature as bytea hex text.
Params issue_command_params(const Command& stored, std::optional<std::int64_t> host_run = {},
                            std::optional<std::int64_t> host_ref = {});

// Stores one command at its reserved seq; returns the seq it is stored at, which is an earlier
// one when (host_run, host_ref) was already stored by an attempt whose commit reply was lost.
std::int64_t issue_command(Connection& conn, const Command& stored,
                           std::optional<std::int64_t> host_run = {},
                           std::optional<std::int64_t> host_ref = {});

}  // namespace relay::db

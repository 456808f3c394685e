#pragma once

#include <cstdint>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/shared/command.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::dbcli {

// How every tool of relay-db stores commands since writers may no longer INSERT into commands
// (schema/006): inside one transaction the caller opened, reserve a block of seqs (the robot's
// sequence row stays locked until the caller commits, so commands commit in seq order), give
// each command its seq, sign the stored form, and hand it to issue_command().

// The database's clock as microseconds since the epoch: the clock the robot judges expiry by.
TimePoint database_now(db::Connection& conn);

// reserve_command_seq(robot, count): the first seq of the block.
std::int64_t reserve_command_seqs(db::Connection& conn, std::int32_t robot_id, std::int32_t count);

// Sets each command's seq (first_seq, first_seq + 1, ...), converts it to as_stored form, signs
// it when `signer` is given and stores it with issue_command(), pipelined when there are many.
// Throws db::DbError on refusal; the caller's transaction then rolls back as a whole.
void issue_commands(db::Connection& conn, std::vector<Command>& commands, std::int64_t first_seq,
                    const signing::CommandSigner* signer);

}  // namespace relay::dbcli

#pragma once

#include <cstdint>
#include <vector>

#include "relay/db/command_issue.hpp"
#include "relay/db/connection.hpp"
#include "relay/command.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::dbcli {

// How relay-db's tools store commands: db::command_issue.hpp's path (reserve a block of seqs in
// the caller's transaction, then issue_command for each), signing each in its stored form.

// The database's clock as microseconds since the epoch: the clock the robot judges expiry by.
TimePoint database_now(db::Connection& conn);

// Sets each command's seq (first_seq, first_seq + 1, ...), converts it to as_stored form, signs
// it when `signer` is given and stores it with issue_command(), pipelined when there are many.
// Throws db::DbError on refusal; the caller's transaction then rolls back as a whole.
void issue_commands(db::Connection& conn, std::vector<Command>& commands, std::int64_t first_seq,
                    const signing::CommandSigner* signer);

}  // namespace relay::dbcli

#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "relay/db/connection.hpp"
#include "relay/outbox/host_run.hpp"
#include "relay/outbox/records.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::outbox {

struct IssuedCommands {
  std::int64_t written = 0;
  std::int64_t duplicates = 0;  // stored by an earlier attempt whose commit reply was lost
};

// Stores commands the only way a writer may: inside the caller's transaction it reserves one
// block of seqs per robot (reserve_command_seq, whose lock on the robot's sequence row lasts
// until the commit, so commands commit in seq order whatever other writers do), gives the
// commands their seqs in queue order, signs each in the form the database stores (as_stored)
// when a signer is given, and stores it with issue_command. With a run, each command carries
// (run id, host_ref) and one that an earlier attempt already stored is not stored again.
IssuedCommands issue_commands(db::Connection& conn, std::span<const CommandRecord> commands,
                              const std::optional<HostRun>& run,
                              const signing::CommandSigner* signer);

}  // namespace relay::outbox

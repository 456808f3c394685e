#include "relay/outbox/command_issuer.hpp"

#include <cmath>
#include <map>

#include "relay/db/command_issue.hpp"

namespace relay::outbox {

IssuedCommands issue_commands(db::Connection& conn, std::span<const CommandRecord> commands,
                              const std::optional<HostRun>& run,
                              const signing::CommandSigner* signer) {
  // One block per robot, reserved in ascending robot order: two writers that both hold several
  // robots' locks always take them in the same order, so they can wait but never deadlock.
  std::map<std::int32_t, std::int32_t> per_robot;
  for (const CommandRecord& r : commands) ++per_robot[r.command.robot_id];
  std::map<std::int32_t, std::int64_t> next_seq;
  for (const auto& [robot, count] : per_robot) {
    next_seq[robot] = db::reserve_command_seqs(conn, robot, count);
  }

  IssuedCommands issued;
  for (const CommandRecord& r : commands) {
    Command c = as_stored(r.command);
    // An absent speed and a NaN one are both written as NULL, which the robot reads as absent;
    // the signature must cover what it reads.
    if (c.speed_mps && std::isnan(*c.speed_mps)) c.speed_mps.reset();
    c.seq = next_seq[c.robot_id]++;
    c.key_id.clear();
    c.signature.clear();
    if (signer != nullptr) signer->sign_in_place(c);
    const std::optional<std::int64_t> host_run = run ? std::optional(run->run_id) : std::nullopt;
    const std::optional<std::int64_t> host_ref = run ? std::optional(r.host_ref) : std::nullopt;
    const std::int64_t stored = db::issue_command(conn, c, host_run, host_ref);
    // issue_command returns the seq the command is stored at: ours when it stored it now, the
    // earlier one when an attempt before this one already did.
    if (stored == c.seq) {
      ++issued.written;
    } else {
      ++issued.duplicates;
    }
  }
  return issued;
}

}  // namespace relay::outbox

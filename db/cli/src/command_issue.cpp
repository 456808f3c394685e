#include "relay/dbcli/command_issue.hpp"

#include <string>

#include "relay/db/command_issue.hpp"
#include "relay/db/pipeline.hpp"

namespace relay::dbcli {

namespace {

// Up to this many commands go one statement at a time; more are pipelined, prepared once per
// session (parsing the call for every row of a 10,000-row backlog would double its cost).
constexpr std::size_t kPipelineFrom = 8;
constexpr const char* kIssueStatement = "relay_dbcli_issue_command";

}  // namespace

TimePoint database_now(db::Connection& conn) {
  const std::int64_t us =
      conn.exec("SELECT trunc(extract(epoch FROM clock_timestamp()) * 1000000)::bigint")
          .int64(0, 0);
  return TimePoint(std::chrono::microseconds(us));
}

void issue_commands(db::Connection& conn, std::vector<Command>& commands, std::int64_t first_seq,
                    const signing::CommandSigner* signer) {
  for (std::size_t i = 0; i < commands.size(); ++i) {
    commands[i] = as_stored(std::move(commands[i]));
    commands[i].seq = first_seq + static_cast<std::int64_t>(i);
    if (signer != nullptr) signer->sign_in_place(commands[i]);
  }
  if (commands.size() < kPipelineFrom) {
    for (const Command& c : commands) db::issue_command(conn, c);
    return;
  }
  // Asked of the server rather than remembered: a reconnected session has lost it.
  if (conn.exec("SELECT 1 FROM pg_prepared_statements WHERE name = $1",
                db::Params().add(kIssueStatement))
          .rows() == 0) {
    conn.prepare(kIssueStatement, db::kIssueCommandSql);
  }
  db::Pipeline pipeline(conn);
  for (const Command& c : commands)
    pipeline.send_prepared(kIssueStatement, db::issue_command_params(c));
  pipeline.sync();
}

}  // namespace relay::dbcli

#include "relay/dbcli/command_issue.hpp"

#include <cmath>
#include <string>

#include "relay/db/pipeline.hpp"

namespace relay::dbcli {

namespace {

// Times travel as integer microseconds and become timestamptz in the server by interval
// arithmetic on integers, so what is stored is exactly what was signed (no float rounding).
constexpr const char* kIssueSql =
    "SELECT issue_command($1::integer, $2::bigint, "
    "'epoch'::timestamptz + $3::bigint * interval '1 microsecond', "
    "'epoch'::timestamptz + $4::bigint * interval '1 microsecond', $5, $6, $7::float8, "
    "$8::float8, $9::float8, $10::float8, $11, $12, $13::bytea)";
// Up to this many commands go one statement at a time; more are pipelined, prepared once per
// session (parsing the call for every row of a 10,000-row backlog would double its cost).
constexpr std::size_t kPipelineFrom = 8;
constexpr const char* kIssueStatement = "relay_dbcli_issue_command";

std::string hex_bytea(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out = "\\x";
  out.reserve(2 + 2 * bytes.size());
  for (const std::uint8_t b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 0x0f];
  }
  return out;
}

// NaN is what the robot reads for NULL, so a NaN is stored as NULL (never as 'NaN', which the
// schema refuses as not finite).
void add_number(db::Params& params, double v) {
  if (std::isnan(v)) {
    params.add_null();
  } else {
    params.add(v);
  }
}

void add_text_or_null(db::Params& params, const std::string& text) {
  if (text.empty()) {
    params.add_null();
  } else {
    params.add(text);
  }
}

db::Params issue_params(const Command& c) {
  db::Params p;
  p.add(c.robot_id)
      .add(c.seq)
      .add(static_cast<std::int64_t>(c.issued_at.time_since_epoch().count()))
      .add(static_cast<std::int64_t>(c.expires_at.time_since_epoch().count()))
      .add(c.kind);
  add_text_or_null(p, c.mode_text);
  if (c.speed_mps) {
    add_number(p, *c.speed_mps);
  } else {
    p.add_null();
  }
  add_number(p, c.twist.vx_mps);
  add_number(p, c.twist.vy_mps);
  add_number(p, c.twist.wz_radps);
  add_text_or_null(p, c.rule);
  add_text_or_null(p, c.key_id);
  if (c.signature.empty()) {
    p.add_null();
  } else {
    p.add(hex_bytea(c.signature));
  }
  return p;
}

}  // namespace

TimePoint database_now(db::Connection& conn) {
  const std::int64_t us =
      conn.exec("SELECT trunc(extract(epoch FROM clock_timestamp()) * 1000000)::bigint")
          .int64(0, 0);
  return TimePoint(std::chrono::microseconds(us));
}

std::int64_t reserve_command_seqs(db::Connection& conn, std::int32_t robot_id, std::int32_t count) {
  return conn
      .exec("SELECT reserve_command_seq($1::integer, $2::integer)",
            db::Params().add(robot_id).add(count))
      .int64(0, 0);
}

void issue_commands(db::Connection& conn, std::vector<Command>& commands, std::int64_t first_seq,
                    const signing::CommandSigner* signer) {
  for (std::size_t i = 0; i < commands.size(); ++i) {
    commands[i] = as_stored(std::move(commands[i]));
    commands[i].seq = first_seq + static_cast<std::int64_t>(i);
    if (signer != nullptr) signer->sign_in_place(commands[i]);
  }
  if (commands.size() < kPipelineFrom) {
    for (const Command& c : commands) conn.exec(kIssueSql, issue_params(c));
    return;
  }
  // Asked of the server rather than remembered: a reconnected session has lost it.
  if (conn.exec("SELECT 1 FROM pg_prepared_statements WHERE name = $1",
                db::Params().add(kIssueStatement))
          .rows() == 0) {
    conn.prepare(kIssueStatement, kIssueSql);
  }
  db::Pipeline pipeline(conn);
  for (const Command& c : commands) pipeline.send_prepared(kIssueStatement, issue_params(c));
  pipeline.sync();
}

}  // namespace relay::dbcli

#include "command_issuer.hpp"

#include <charconv>
#include <cmath>

#include "relay/db/command_issue.hpp"
#include "relay/db/pipeline.hpp"
#include "relay/db/transaction.hpp"
#include "relay/time_text.hpp"

namespace relay::e2e {

namespace {

std::optional<std::string> number_text(std::optional<double> v) {
  if (!v || std::isnan(*v)) return std::nullopt;
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, *v);
  return std::string(buffer, end);
}

}  // namespace

std::string to_hex(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (const std::uint8_t b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 0x0f];
  }
  return out;
}

Command make_mode_command(std::int32_t robot_id, std::string_view mode,
                          std::optional<double> speed_mps, std::chrono::milliseconds ttl,
                          TimePoint issued_at) {
  Command c;
  c.robot_id = robot_id;
  c.issued_at = issued_at;
  c.expires_at = issued_at + ttl;
  c.kind = std::string(kCommandKindMode);
  c.mode_text = std::string(mode);
  c.speed_mps = speed_mps;
  c.rule = "e2e";
  return as_stored(c);
}

Command CommandIssuer::signed_form(Command command) const {
  command = as_stored(std::move(command));
  command.key_id.clear();
  command.signature.clear();
  if (signer_) signer_->sign_in_place(command);
  return command;
}

std::int64_t reserve_seqs(db::Connection& conn, std::int32_t robot_id, std::int32_t count) {
  return db::reserve_command_seqs(conn, robot_id, count);
}

void issue_stored(db::Connection& conn, const Command& stored) {
  db::issue_command(conn, stored);
}

std::int64_t CommandIssuer::issue(db::Connection& conn, Command command) const {
  return issue_all(conn, {std::move(command)});
}

std::int64_t CommandIssuer::issue_all(db::Connection& conn, std::vector<Command> commands) const {
  if (commands.empty()) return 0;
  db::Transaction tx(conn);
  const std::int64_t first =
      reserve_seqs(conn, commands.front().robot_id, static_cast<std::int32_t>(commands.size()));
  for (std::size_t i = 0; i < commands.size(); ++i) {
    commands[i].seq = first + static_cast<std::int64_t>(i);
    commands[i] = signed_form(std::move(commands[i]));
  }
  if (commands.size() == 1) {
    issue_stored(conn, commands.front());
  } else {
    db::Pipeline pipeline(conn);
    for (const Command& c : commands)
      pipeline.send(db::kIssueCommandSql, db::issue_command_params(c));
    pipeline.sync();
  }
  tx.commit();
  return first;
}

std::int64_t CommandIssuer::issue_mode(db::Connection& conn, std::int32_t robot_id,
                                       std::string_view mode, std::optional<double> speed_mps,
                                       std::chrono::milliseconds ttl) const {
  return issue(conn, make_mode_command(robot_id, mode, speed_mps, ttl, now_us()));
}

std::int64_t insert_raw(db::Connection& conn, const RawCommandRow& r) {
  db::Transaction tx(conn);
  const std::int64_t seq = r.seq ? *r.seq : reserve_seqs(conn, r.robot_id, 1);
  db::Params p;
  p.add(r.robot_id).add(seq).add(r.issued_at).add(r.expires_at).add(r.kind).add(r.mode);
  p.add(r.speed_mps).add(r.vx_mps).add(r.vy_mps).add(r.wz_radps).add(r.rule).add(r.key_id);
  p.add(r.signature_hex);
  conn.exec(
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode, speed_mps, vx_mps, "
      "vy_mps, wz_radps, rule, key_id, signature) VALUES ($1, $2, $3::timestamptz, "
      "$4::timestamptz, $5, $6, $7::float8, $8::float8, $9::float8, $10::float8, $11, $12, "
      "decode($13, 'hex'))",
      p);
  tx.commit();
  return seq;
}

RawCommandRow raw_row_of(const Command& c) {
  RawCommandRow r;
  r.robot_id = c.robot_id;
  r.issued_at = to_timestamptz(c.issued_at);
  r.expires_at = to_timestamptz(c.expires_at);
  r.kind = c.kind;
  if (!c.mode_text.empty()) r.mode = c.mode_text;
  r.speed_mps = number_text(c.speed_mps);
  r.vx_mps = number_text(c.twist.vx_mps);
  r.vy_mps = number_text(c.twist.vy_mps);
  r.wz_radps = number_text(c.twist.wz_radps);
  if (!c.rule.empty()) r.rule = c.rule;
  if (!c.key_id.empty()) r.key_id = c.key_id;
  if (!c.signature.empty()) r.signature_hex = to_hex(c.signature);
  return r;
}

}  // namespace relay::e2e

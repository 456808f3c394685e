#include "relay/db/command_issue.hpp"

#include <cmath>
#include <string>

namespace relay::db {

namespace {

void add_number(Params& params, std::optional<double> v) {
  if (!v || std::isnan(*v)) {
    params.add_null();  // never 'NaN', which the schema refuses as not finite
  } else {
    params.add(*v);
  }
}

void add_text_or_null(Params& params, const std::string& text) {
  if (text.empty()) {
    params.add_null();
  } else {
    params.add(text);
  }
}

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

}  // namespace

std::int64_t reserve_command_seqs(Connection& conn, std::int32_t robot_id, std::int32_t count) {
  return conn
      .exec("SELECT reserve_command_seq($1::integer, $2::integer)",
            Params().add(robot_id).add(count))
      .int64(0, 0);
}

Params issue_command_params(const Command& c, std::optional<std::int64_t> host_run,
                            std::optional<std::int64_t> host_ref) {
  Params p;
  p.add(c.robot_id)
      .add(c.seq)
      .add(static_cast<std::int64_t>(c.issued_at.time_since_epoch().count()))
      .add(static_cast<std::int64_t>(c.expires_at.time_since_epoch().count()))
      .add(c.kind);
  add_text_or_null(p, c.mode_text);
  add_number(p, c.speed_mps);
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
  p.add(host_run).add(host_ref);
  return p;
}

std::int64_t issue_command(Connection& conn, const Command& stored,
                           std::optional<std::int64_t> host_run,
                           std::optional<std::int64_t> host_ref) {
  return conn.exec(kIssueCommandSql, issue_command_params(stored, host_run, host_ref)).int64(0, 0);
}

}  // namespace relay::db

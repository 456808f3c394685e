#include "relay/outbox/command_issuer.hpp"

#include <cmath>
#include <map>

#include "relay/shared/time_text.hpp"

namespace relay::outbox {

namespace {

constexpr const char* kReserveSql = "SELECT reserve_command_seq($1::integer, $2::integer)";
constexpr const char* kIssueSql =
    "SELECT issue_command($1::integer, $2::bigint, $3::timestamptz, $4::timestamptz, $5::text, "
    "$6::text, $7::float8, $8::float8, $9::float8, $10::float8, $11::text, $12::text, "
    "$13::bytea, $14::bigint, $15::bigint)";

db::Params& add_number(db::Params& params, std::optional<double> value) {
  if (!value || std::isnan(*value)) return params.add_null();
  return params.add(*value);
}

std::string bytea_hex(const std::vector<std::uint8_t>& bytes) {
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

db::Params issue_command_params(const Command& c, std::optional<std::int64_t> host_run,
                                std::optional<std::int64_t> host_ref) {
  db::Params p;
  p.add(c.robot_id).add(c.seq).add(to_timestamptz(c.issued_at)).add(to_timestamptz(c.expires_at));
  p.add(c.kind);
  if (c.mode_text.empty()) {
    p.add_null();
  } else {
    p.add(c.mode_text);
  }
  add_number(p, c.speed_mps);
  add_number(p, c.twist.vx_mps);
  add_number(p, c.twist.vy_mps);
  add_number(p, c.twist.wz_radps);
  p.add(c.rule);
  if (c.key_id.empty()) {
    p.add_null().add_null();
  } else {
    p.add(c.key_id).add(bytea_hex(c.signature));
  }
  p.add(host_run).add(host_ref);
  return p;
}

IssuedCommands issue_commands(db::Connection& conn, std::span<const CommandRecord> commands,
                              const std::optional<HostRun>& run,
                              const signing::CommandSigner* signer) {
  // One block per robot, reserved in ascending robot order: two writers that both hold several
  // robots' locks always take them in the same order, so they can wait but never deadlock.
  std::map<std::int32_t, std::int32_t> per_robot;
  for (const CommandRecord& r : commands) ++per_robot[r.command.robot_id];
  std::map<std::int32_t, std::int64_t> next_seq;
  for (const auto& [robot, count] : per_robot) {
    next_seq[robot] = conn.exec(kReserveSql, db::Params().add(robot).add(count)).int64(0, 0);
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
    const std::int64_t stored =
        conn.exec(kIssueSql, issue_command_params(c, host_run, host_ref)).int64(0, 0);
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

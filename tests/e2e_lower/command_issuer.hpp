#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/command.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::e2e {

// A mode command (stored form: NaN twist) valid from `issued_at` for `ttl`.
Command make_mode_command(std::int32_t robot_id, std::string_view mode,
                          std::optional<double> speed_mps, std::chrono::milliseconds ttl,
                          TimePoint issued_at);

// Issues commands as a host does since schema/006: in one transaction, reserve_command_seq for
// the robot, then issue_command for each (pipelined when many), each signed over its stored form
// at its seq. Values are parameters; times travel as integer microseconds, so what is stored is
// exactly what was signed.
class CommandIssuer {
 public:
  // No signer: unsigned rows.
  explicit CommandIssuer(std::optional<signing::CommandSigner> signer = std::nullopt)
      : signer_(std::move(signer)) {}

  // Returns the seq the database assigned.
  std::int64_t issue(db::Connection& conn, Command command) const;
  // All in one transaction, at consecutive seqs; returns the first.
  std::int64_t issue_all(db::Connection& conn, std::vector<Command> commands) const;

  // A mode command from now (the test host's clock, which is the database's here).
  std::int64_t issue_mode(db::Connection& conn, std::int32_t robot_id, std::string_view mode,
                          std::optional<double> speed_mps, std::chrono::milliseconds ttl) const;

  // `command` (robot id and seq set) in stored form, signed when there is a signer.
  Command signed_form(Command command) const;

 private:
  std::optional<signing::CommandSigner> signer_;
};

// Within an open transaction: reserves `count` seqs for the robot and returns the first.
std::int64_t reserve_seqs(db::Connection& conn, std::int32_t robot_id, std::int32_t count);
// Within an open transaction: stores `stored` (seq reserved) with issue_command.
void issue_stored(db::Connection& conn, const Command& stored);

// A row as a tampered database could hold it, inserted by the owner directly into `commands`
// at a seq reserved for it (so the writers' seqs stay consistent). Every value is the text of a
// parameter, cast by the server, so rows the robot must refuse ('infinity', 'NaN', 10 kB of
// text) can be written; NULL columns are empty optionals. `seq` set: that seq (the owner
// bypassing the reservation, with the seq trigger disabled); else one is reserved.
struct RawCommandRow {
  std::int32_t robot_id = 1;
  std::optional<std::int64_t> seq;
  std::string issued_at = "now";
  std::string expires_at;
  std::string kind = "mode";
  std::optional<std::string> mode;
  std::optional<std::string> speed_mps;
  std::optional<std::string> vx_mps;
  std::optional<std::string> vy_mps;
  std::optional<std::string> wz_radps;
  std::optional<std::string> rule;
  std::optional<std::string> key_id;
  std::optional<std::string> signature_hex;
};
std::int64_t insert_raw(db::Connection& conn, const RawCommandRow& row);
// The raw row holding exactly `stored`'s fields (a signed command, to be stored elsewhere).
RawCommandRow raw_row_of(const Command& stored);

std::string to_hex(const std::vector<std::uint8_t>& bytes);

}  // namespace relay::e2e

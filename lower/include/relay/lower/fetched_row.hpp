#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "relay/command.hpp"

namespace relay::lower {

// One row of db::kFetchCommandsSql exactly as the server sent it: text, nothing converted yet.
// NULL columns are empty optionals.
struct CommandRowText {
  std::int64_t seq = 0;
  std::string_view issued_at_us;
  std::string_view expires_at_us;
  std::string_view kind;
  std::string_view mode;
  std::optional<std::string_view> speed_mps;
  std::optional<std::string_view> vx_mps;
  std::optional<std::string_view> vy_mps;
  std::optional<std::string_view> wz_radps;
  std::string_view rule;
  std::string_view key_id;
  std::string_view signature_hex;  // empty: no signature
};

// A fetched row: the command, or, when a column could not be converted (a time beyond int64
// microseconds or infinite, a number that is not one, a signature that is not hex), the reason
// it is acked rejected. Either way it has its seq, so it is acked and never read again.
struct FetchedRow {
  Command command;         // seq and robot_id always set
  std::string unreadable;  // empty when the row converted
};

FetchedRow convert_command_row(std::int32_t robot_id, const CommandRowText& text);

}  // namespace relay::lower

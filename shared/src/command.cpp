#include "relay/command.hpp"

#include <limits>

namespace relay {

Command as_stored(Command command) {
  if (command.kind != kCommandKindTwist) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    command.twist = {nan, nan, nan};
  }
  return command;
}

std::string_view to_string(AckStatus status) {
  switch (status) {
    case AckStatus::kExecuted:
      return "executed";
    case AckStatus::kRejected:
      return "rejected";
    case AckStatus::kSuperseded:
      return "superseded";
    case AckStatus::kExpired:
      return "expired";
  }
  return "unknown";
}

std::optional<AckStatus> parse_ack_status(std::string_view text) {
  for (AckStatus s :
       {AckStatus::kExecuted, AckStatus::kRejected, AckStatus::kSuperseded, AckStatus::kExpired}) {
    if (to_string(s) == text) return s;
  }
  return std::nullopt;
}

}  // namespace relay

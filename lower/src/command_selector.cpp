#include "relay/lower/command_selector.hpp"

namespace relay::lower {

PollPlan plan_poll(const CommandValidator& validator, const std::vector<Command>& rows_by_seq,
                   std::int64_t last_handled_seq, TimePoint now) {
  PollPlan plan;
  plan.last_seq = last_handled_seq;
  std::vector<AcceptedCommand> accepted;
  std::int64_t previous = last_handled_seq;
  for (const Command& row : rows_by_seq) {
    // Each row is judged against the one before it, so a batch is checked for strict order too.
    Verdict verdict = validator.validate(row, previous, now);
    previous = std::max(previous, row.seq);
    if (auto* ok = std::get_if<AcceptedCommand>(&verdict)) {
      accepted.push_back(std::move(*ok));
    } else {
      auto& refused = std::get<RefusedCommand>(verdict);
      plan.acks.push_back({row.seq, refused.status, std::move(refused.reason)});
    }
  }
  plan.last_seq = previous;
  if (!accepted.empty()) {
    const std::int64_t newest = accepted.back().command.seq;
    for (std::size_t i = 0; i + 1 < accepted.size(); ++i) {
      plan.acks.push_back({accepted[i].command.seq, AckStatus::kSuperseded,
                           "superseded by seq " + std::to_string(newest) + " in the same poll"});
    }
    plan.execute = std::move(accepted.back());
  }
  return plan;
}

}  // namespace relay::lower

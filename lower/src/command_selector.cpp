#include "relay/lower/command_selector.hpp"

namespace relay::lower {

BatchPlan plan_batch(const CommandValidator& validator, const std::vector<FetchedRow>& rows,
                     std::int64_t last_handled_seq, TimePoint now) {
  BatchPlan plan;
  for (const FetchedRow& row : rows) {
    const std::int64_t seq = row.command.seq;
    if (!row.unreadable.empty()) {
      plan.acks.push_back({seq, AckStatus::kRejected, row.unreadable});
      continue;
    }
    Verdict verdict = validator.validate(row.command, last_handled_seq, now);
    if (auto* refused = std::get_if<RefusedCommand>(&verdict)) {
      plan.acks.push_back({seq, refused->status, std::move(refused->reason)});
      continue;
    }
    plan.execute = std::move(std::get<AcceptedCommand>(verdict));
    if (seq - 1 > last_handled_seq) {  // no overflow: seq > last_handled_seq here
      plan.superseded =
          SupersededRange{last_handled_seq, seq, "superseded by seq " + std::to_string(seq), {}};
    }
    break;
  }
  return plan;
}

}  // namespace relay::lower

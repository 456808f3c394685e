#include "relay/host/command_writer.hpp"

#include <cmath>

namespace relay::host {

CommandWriter::CommandWriter(outbox::Outbox& outbox, CommandWriterOptions options,
                             std::int64_t last_seq)
    : outbox_(outbox), options_(options), seq_(last_seq) {}

bool CommandWriter::offer(const decision::Decision& decision, TimePoint now,
                          const std::optional<std::string>& rule_text) {
  const bool changed = !last_mode_ || *last_mode_ != decision.mode ||
                       std::fabs(last_speed_ - decision.speed_mps) > 1e-6;
  if (!changed && now - last_issued_ < options_.refresh_period) return false;
  outbox::CommandRecord record;
  Command& c = record.command;
  c.robot_id = options_.robot_id;
  c.seq = ++seq_;
  c.issued_at = now;
  c.expires_at = now + options_.ttl;
  c.kind = std::string(kCommandKindMode);
  c.mode_text = std::string(to_string(decision.mode));
  c.speed_mps = decision.speed_mps;
  c.rule = rule_text ? *rule_text : decision.explanation.to_string();
  outbox_.push(std::move(record));
  ++issued_;
  if (changed) ++by_rule_[decision.explanation.rule];
  last_mode_ = decision.mode;
  last_speed_ = decision.speed_mps;
  last_issued_ = now;
  return true;
}

}  // namespace relay::host

#include "relay/host/command_writer.hpp"

#include <cmath>

namespace relay::host {

namespace {

// A rule text cut to what the table stores, at a UTF-8 character boundary, so an explanation
// that grew long never gets the command refused.
std::string bounded_rule(std::string rule) {
  if (rule.size() <= kMaxRuleBytes) return rule;
  std::size_t end = kMaxRuleBytes;
  while (end > 0 && (static_cast<unsigned char>(rule[end]) & 0xC0) == 0x80) --end;
  rule.resize(end);
  return rule;
}

}  // namespace

CommandWriter::CommandWriter(outbox::Outbox& outbox, CommandWriterOptions options)
    : outbox_(outbox), options_(options) {}

bool CommandWriter::offer(const decision::Decision& decision, TimePoint now,
                          const std::optional<std::string>& rule_text) {
  const bool changed = !last_mode_ || *last_mode_ != decision.mode ||
                       std::fabs(last_speed_ - decision.speed_mps) > 1e-6;
  if (!changed && now - last_issued_ < options_.refresh_period) return false;
  outbox::CommandRecord record;
  Command& c = record.command;
  c.robot_id = options_.robot_id;
  c.issued_at = now;
  c.expires_at = now + options_.ttl;
  c.kind = std::string(kCommandKindMode);
  c.mode_text = std::string(to_string(decision.mode));
  c.speed_mps = decision.speed_mps;
  c.rule = bounded_rule(rule_text ? *rule_text : decision.explanation.to_string());
  outbox_.push(std::move(record));
  ++issued_;
  if (changed) ++by_rule_[decision.explanation.rule];
  last_mode_ = decision.mode;
  last_speed_ = decision.speed_mps;
  last_issued_ = now;
  return true;
}

}  // namespace relay::host

#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "relay/decision/decision.hpp"
#include "relay/outbox/outbox.hpp"

namespace relay::host {

struct CommandWriterOptions {
  std::int32_t robot_id = 1;
  // Each command is a lease: the robot stops by itself when it runs out without a successor.
  std::chrono::milliseconds ttl{400};
  // An unchanged decision is re-issued this often so the lease never lapses while it holds.
  std::chrono::milliseconds refresh_period{150};
};

// The longest `rule` the commands table takes (schema 006); longer explanations are cut.
inline constexpr std::size_t kMaxRuleBytes = 200;

// Turns decisions into command rows: expires_at = issued_at + ttl, and the rule that produced
// it. A row is issued when the decision changes or the lease needs refreshing. Seqs are not
// ours to choose: the database assigns them when the outbox stores the row.
class CommandWriter {
 public:
  CommandWriter(outbox::Outbox& outbox, CommandWriterOptions options);

  // Returns true when a command row was queued. `rule_text` overrides the decision's own
  // explanation in the row's `rule` column (e.g. the fusion policy's fuller account).
  bool offer(const decision::Decision& decision, TimePoint now,
             const std::optional<std::string>& rule_text = std::nullopt);

  std::int64_t issued() const { return issued_; }
  // Commands issued per rule id, for the summary ("avoidance actions taken").
  const std::map<std::string, std::int64_t>& by_rule() const { return by_rule_; }

 private:
  outbox::Outbox& outbox_;
  CommandWriterOptions options_;
  std::int64_t issued_ = 0;
  std::optional<MovementMode> last_mode_;
  double last_speed_ = 0.0;
  TimePoint last_issued_{};
  std::map<std::string, std::int64_t> by_rule_;
};

}  // namespace relay::host

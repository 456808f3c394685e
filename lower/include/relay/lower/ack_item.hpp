#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "relay/command.hpp"

namespace relay::lower {

// One command's ack.
struct AckRow {
  std::int64_t seq = 0;
  AckStatus status = AckStatus::kRejected;
  std::string reason;
  TimePoint received_at{};
  std::optional<TimePoint> executed_at;
};

// Every row of the robot in (after_seq, below_seq), both ends excluded, that has no ack yet,
// acked superseded with `reason` in ONE statement however many rows it holds: a backlog of ten
// thousand rows costs the robot one statement, not ten thousand.
struct SupersededRange {
  std::int64_t after_seq = 0;
  std::int64_t below_seq = 0;
  std::string reason;
  TimePoint received_at{};
};

// Rows at or below upto_seq (and above upto_seq - window) that have no ack: committed after the
// robot had handled the seqs above them (a row the owner inserted late, bypassing
// issue_command). Acked superseded, with the database's clock.
struct LateRowSweep {
  std::int64_t upto_seq = 0;
  std::int64_t window = 20000;
};

// What the record writer stores, in the order the robot decided it: an individual ack queued
// before a range that covers its seq is stored first, and ON CONFLICT DO NOTHING keeps exactly
// one ack per row either way.
using AckItem = std::variant<AckRow, SupersededRange, LateRowSweep>;

}  // namespace relay::lower

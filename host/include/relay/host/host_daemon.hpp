#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>

#include "relay/decision/avoidance_policy.hpp"
#include "relay/host/command_writer.hpp"
#include "relay/laser/scip_client.hpp"
#include "relay/outbox/outbox.hpp"

namespace relay::host {

struct HostDaemonOptions {
  std::int32_t robot_id = 1;
  laser::ScipClientConfig laser;
  decision::PolicyKind policy = decision::PolicyKind::kPaper;
  decision::PlatformConfig platform;
  CommandWriterOptions commands;
  // The run's first scan seq (start_host_run): after every seq an earlier run stored or
  // assigned, so a restart never reuses one.
  std::int64_t first_scan_seq = 1;
};

struct HostCounters {
  std::int64_t scans = 0;
  std::int64_t laser_errors = 0;
  std::int64_t decisions = 0;
};

// The command to issue and the text recorded in its `rule` column.
struct FusedDecision {
  decision::Decision decision;
  std::string text;
};
// Optional fusion of a decision with what the camera sees: given the obstacle rule's decision,
// returns the decision to issue (see host/fusion). Without one the obstacle rule decides alone.
using DecisionFilter = std::function<FusedDecision(const decision::Decision&)>;

// The host computer's loop on one io_context: every laser scan goes to the outbox (laser_scans)
// and through the avoidance policy; the decision, optionally fused with the target the camera
// sees, becomes a command row. The database is never waited on: the outbox writes.
class HostDaemon {
 public:
  HostDaemon(boost::asio::io_context& io, HostDaemonOptions options, outbox::Outbox& outbox);

  void set_decision_filter(DecisionFilter filter) { filter_ = std::move(filter); }
  void start();
  void stop();

  const HostCounters& counters() const { return counters_; }
  const CommandWriter& commands() const { return writer_; }

 private:
  void on_scan(const laser::LaserScan& scan);

  HostDaemonOptions options_;
  outbox::Outbox& outbox_;
  laser::ScipClient laser_;
  std::unique_ptr<decision::AvoidancePolicy> policy_;
  CommandWriter writer_;
  DecisionFilter filter_;
  std::int64_t scan_seq_;  // the last scan seq assigned in this run
  HostCounters counters_;
};

}  // namespace relay::host

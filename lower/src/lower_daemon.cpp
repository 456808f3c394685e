#include "relay/lower/lower_daemon.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <stdexcept>

#include "relay/lower/checked_time.hpp"
#include "relay/lower/number_text.hpp"
#include "relay/time_text.hpp"

namespace relay::lower {

namespace {

constexpr std::chrono::milliseconds kWatchdogPeriod{20};

TimePoint system_now() {
  return now_us();
}

std::string signing_summary(const SigningPolicy& s) {
  std::string out = s.require_signatures ? "signatures required" : "UNSIGNED commands accepted";
  out += " (" + std::to_string(s.verifier.size()) + " trusted key(s)";
  if (s.allow_unsigned_stop) out += ", unsigned stops allowed";
  return out + ")";
}

}  // namespace

LowerDaemon::LowerDaemon(boost::asio::io_context& io, LowerDaemonOptions options,
                         CommandValidator validator, MotionOutput& output)
    : io_(io),
      options_(std::move(options)),
      validator_(std::move(validator)),
      output_(output),
      watchdog_timer_(io),
      feedback_timer_(io),
      sweep_timer_(io),
      odometry_(validator_.kinematics()),
      last_db_ok_(std::chrono::steady_clock::now()) {}

LowerDaemon::~LowerDaemon() {
  stop();
}

void LowerDaemon::start() {
  running_ = true;
  if (!records_) {
    RecordWriterOptions record_options;
    record_options.session = options_.session;
    records_.emplace(options_.dsn, options_.robot_id, record_options);
  }
  record_event("started", "polling every " + std::to_string(options_.poll_period.count()) +
                              (options_.notify ? " ms, woken by NOTIFY; " : " ms, NOTIFY off; ") +
                              signing_summary(validator_.signing()));
  last_db_ok_ = std::chrono::steady_clock::now();
  if (!fetcher_) {
    CommandFetcherOptions fetch_options;
    fetch_options.dsn = options_.dsn;
    fetch_options.robot_id = options_.robot_id;
    fetch_options.poll_period = options_.poll_period;
    fetch_options.notify = options_.notify;
    fetch_options.fetch_limit = options_.fetch_limit;
    fetch_options.session = options_.session;
    fetch_options.reply_limit = options_.reply_limit;
    fetcher_.emplace(io_, std::move(fetch_options),
                     CommandFetcherHandlers{
                         [this](const FetcherSession& s) { on_connected(s); },
                         [this](FetchResult r) { on_fetched(std::move(r)); },
                         [this](const FetcherFailure& f) { on_failed(f); },
                         [](std::exception_ptr e) { std::rethrow_exception(e); },
                     });
  }
  fetcher_->start();
  schedule_sweep();
  on_watchdog();
  if (options_.feedback_period.count() > 0) flush_feedback();
}

void LowerDaemon::stop() {
  if (!running_) return;
  running_ = false;
  watchdog_timer_.cancel();
  feedback_timer_.cancel();
  sweep_timer_.cancel();
  output_.stop();
  if (fetcher_) {
    const CommandFetcherStats stats = fetcher_->stats();
    counters_.notifications = stats.notifications;
    fetcher_.reset();  // returns at once: every wait in it is interruptible
  }
  connected_ = false;
  flush_acks();
  hand_over_feedback();
  record_event("stopped", "executed " + std::to_string(counters_.executed) + ", rejected " +
                              std::to_string(counters_.rejected) + ", watchdog stops " +
                              std::to_string(counters_.watchdog_stops));
  // The wheels are stopped already; what the robot did is stored before it goes.
  if (records_) {
    records_->flush(std::chrono::milliseconds(2000));
    const RecordWriterStats stats = records_->stats();
    superseded_stored_ += stats.superseded_rows + stats.late_rows;
  }
  records_.reset();
}

LowerCounters LowerDaemon::counters() const {
  LowerCounters c = counters_;
  if (fetcher_) c.notifications = fetcher_->stats().notifications;
  c.superseded += superseded_stored_;
  if (records_) {
    const RecordWriterStats stats = records_->stats();
    c.superseded += stats.superseded_rows + stats.late_rows;
  }
  return c;
}

void LowerDaemon::on_connected(const FetcherSession& session) {
  if (!cursor_) cursor_.emplace(session.acked_seq);
  cursor_->raise_floor(session.acked_seq);
  connected_ = true;
  tls_ = session.tls;
  spdlog::info("connected to {} as {} ({}); last handled seq {}", session.server, session.login,
               session.tls.empty() ? std::string("no TLS") : session.tls, cursor_->floor());
  queue_sweep();
  generation_ = fetcher_->resume(cursor_->floor(), cursor_->handled(), true);
}

void LowerDaemon::on_fetched(FetchResult result) {
  // The database answered, whatever the answer is for.
  last_db_ok_ = std::chrono::steady_clock::now();
  if (stopped_for_db_) {
    spdlog::info("database reachable again");
    record_event("database_back", "wheels move again on the next valid command");
    stopped_for_db_ = false;
  }
  if (result.generation != generation_ || !cursor_) return;  // read for an older cursor
  ++counters_.polls;
  const TimePoint received_at = system_now();
  FetchedCommands& fetched = result.commands;
  BatchPlan plan = plan_batch(validator_, fetched.rows, cursor_->floor(), fetched.db_now);
  const bool more =
      cursor_->record_batch(fetched.rows, plan.execute.has_value(), options_.fetch_limit);
  handle_plan(std::move(plan), received_at, fetched.db_now);
  flush_acks();
  // With older rows waiting the next turn is read at once, judged after whatever else the loop
  // holds (CAN frames, the heartbeat, the watchdog).
  generation_ = fetcher_->resume(cursor_->floor(), cursor_->handled(), more);
}

void LowerDaemon::on_failed(const FetcherFailure& failure) {
  ++counters_.db_errors;
  switch (failure.what) {
    case FetcherFailure::What::kStatement:
      // Not a connection problem, but the robot cannot make progress either: logged each time.
      spdlog::error("poll: {}", failure.message);
      return;
    case FetcherFailure::What::kLost:
      spdlog::warn("database: {}", failure.message);
      break;
    case FetcherFailure::What::kConnect:
      if (connected_ || counters_.db_errors == 1) spdlog::warn("database: {}", failure.message);
      break;
  }
  connected_ = false;
  tls_.clear();
}

void LowerDaemon::handle_plan(BatchPlan plan, TimePoint received_at, TimePoint db_now) {
  // The command first: the acks only wait in memory for the record writer.
  std::optional<AckRow> executed_ack;
  if (plan.execute) {
    const AcceptedCommand& cmd = *plan.execute;
    const std::int64_t seq = cmd.command.seq;
    if (cmd.fault_reset) {
      // The wheels stay stopped; the ack waits for the drives' answer and goes out with the
      // next poll's acks.
      lease_deadline_.reset();
      output_.stop();
      resets_pending_.insert(seq);
      output_.reset_faults([this, seq, received_at](bool ok, std::string detail) {
        pending_acks_.push_back(AckRow{seq, ok ? AckStatus::kExecuted : AckStatus::kRejected,
                                       ok ? detail : "fault reset failed: " + detail, received_at,
                                       ok ? std::optional(system_now()) : std::nullopt});
        resets_pending_.erase(seq);
        if (ok) {
          ++counters_.executed;
        } else {
          ++counters_.rejected;
        }
        spdlog::info("seq {} fault reset: {}", seq, ok ? "drives re-enabled" : detail);
        record_event("fault_reset", "seq " + std::to_string(seq) + ": " +
                                        (ok ? std::string("drives re-enabled") : detail));
      });
    } else if (!output_.set_motor_rpm(cmd.motor_rpm)) {
      ++counters_.rejected;
      executed_ack = AckRow{seq, AckStatus::kRejected, "drives cannot move: " + output_.status(),
                            received_at, std::nullopt};
      spdlog::warn("seq {} not executed: {}", seq, output_.status());
    } else {
      const TimePoint executed_at = system_now();
      ++counters_.executed;
      // The lease runs on the robot's steady clock, measured from the database's clock, so
      // clock offsets between robot, host and database do not stretch or cut it; clamped and
      // checked, so no row's times can make it longer than the longest lifetime accepted.
      const auto max_lease =
          std::chrono::duration_cast<std::chrono::microseconds>(validator_.limits().max_lifetime);
      lease_deadline_ = deadline_after(std::chrono::steady_clock::now(),
                                       lease_remaining(cmd.command.expires_at, db_now, max_lease));
      lease_seq_ = seq;
      std::string reason = cmd.scaled ? "scaled by " + format_number(cmd.scale_factor) +
                                            " to respect the motor limit"
                                      : "";
      executed_ack = AckRow{seq, AckStatus::kExecuted, std::move(reason), received_at, executed_at};
      spdlog::debug("seq {} executed: {} {}", seq, cmd.command.kind, cmd.command.mode_text);
    }
  }
  for (PlannedAck& a : plan.acks) {
    switch (a.status) {
      case AckStatus::kRejected:
        ++counters_.rejected;
        spdlog::warn("seq {} rejected: {}", a.seq, a.reason);
        break;
      case AckStatus::kExpired:
        ++counters_.expired;
        break;
      case AckStatus::kSuperseded:
      case AckStatus::kExecuted:
        break;
    }
    pending_acks_.push_back(
        AckRow{a.seq, a.status, std::move(a.reason), received_at, std::nullopt});
  }
  // After the individual acks (the writer keeps the order), so a range never pre-empts one.
  if (plan.superseded) {
    plan.superseded->received_at = received_at;
    pending_acks_.push_back(std::move(*plan.superseded));
  }
  if (executed_ack) pending_acks_.push_back(std::move(*executed_ack));
}

void LowerDaemon::schedule_sweep() {
  if (options_.late_row_sweep_period.count() <= 0) return;
  sweep_timer_.expires_after(options_.late_row_sweep_period);
  sweep_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    if (connected_) queue_sweep();
    schedule_sweep();
  });
}

void LowerDaemon::queue_sweep() {
  if (!cursor_ || !records_) return;
  // Every row at or below the floor has its ack queued before this (the writer keeps the
  // order), except fault_resets still waiting for the drives.
  std::int64_t upto = cursor_->floor();
  if (!resets_pending_.empty()) upto = std::min(upto, *resets_pending_.begin() - 1);
  if (upto <= 0) return;
  flush_acks();
  records_->add_acks({LateRowSweep{upto, options_.late_row_sweep_window}});
}

void LowerDaemon::flush_acks() {
  if (pending_acks_.empty() || !records_) return;
  records_->add_acks(std::move(pending_acks_));
  pending_acks_.clear();
}

void LowerDaemon::on_watchdog() {
  const auto now = std::chrono::steady_clock::now();
  if (lease_deadline_ && now >= *lease_deadline_) {
    lease_deadline_.reset();
    output_.stop();
    ++counters_.watchdog_stops;
    spdlog::info("command lease expired without a successor: wheels stopped");
    record_event("lease_expired", "seq " + std::to_string(lease_seq_) +
                                      " ran out without a successor: wheels stopped");
  }
  if (!stopped_for_db_ && now - last_db_ok_ > options_.db_timeout) {
    stopped_for_db_ = true;
    lease_deadline_.reset();
    output_.stop();
    ++counters_.watchdog_stops;
    spdlog::warn("database silent for more than {} ms: wheels stopped",
                 options_.db_timeout.count());
    record_event("database_lost", "silent for more than " +
                                      std::to_string(options_.db_timeout.count()) +
                                      " ms: wheels stopped");
  }
  watchdog_timer_.expires_after(kWatchdogPeriod);
  watchdog_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && running_) on_watchdog();
  });
}

void LowerDaemon::record_feedback(int wheel, double velocity_rpm, std::optional<double> target_rpm,
                                  std::optional<int> statusword, std::optional<int> fault_code,
                                  std::string fault_text) {
  if (wheel < 1 || wheel > 4) return;
  FeedbackRow row{system_now(), wheel,      velocity_rpm,         target_rpm,
                  statusword,   fault_code, std::move(fault_text)};
  if (row.fault_code) {
    pending_feedback_.push_back(std::move(row));
  } else {
    odometry_.update(wheel, velocity_rpm, std::chrono::steady_clock::now());
    odometry_moved_ = true;
    latest_feedback_[wheel - 1] = std::move(row);
  }
}

void LowerDaemon::record_event(std::string event, std::string detail) {
  if (records_) records_->add_event({system_now(), std::move(event), std::move(detail)});
}

void LowerDaemon::hand_over_feedback() {
  for (auto& latest : latest_feedback_) {
    if (latest) pending_feedback_.push_back(std::move(*latest));
    latest.reset();
  }
  if (!records_) return;
  if (odometry_moved_ && odometry_.twist()) {
    const mecanum::Pose2d& p = odometry_.pose();
    records_->add_odometry({{system_now(), p.x_m, p.y_m, p.theta_rad, *odometry_.twist()}});
    odometry_moved_ = false;
  }
  if (pending_feedback_.empty()) return;
  records_->add_feedback(std::move(pending_feedback_));
  pending_feedback_.clear();
}

void LowerDaemon::flush_feedback() {
  hand_over_feedback();
  feedback_timer_.expires_after(options_.feedback_period);
  feedback_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && running_) flush_feedback();
  });
}

}  // namespace relay::lower

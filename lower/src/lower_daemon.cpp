#include "relay/lower/lower_daemon.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <stdexcept>

#include "relay/cli/cli.hpp"
#include "relay/db/command_sql.hpp"
#include "relay/lower/checked_time.hpp"
#include "relay/lower/login_check.hpp"
#include "relay/lower/number_text.hpp"
#include "relay/shared/time_text.hpp"

namespace relay::lower {

namespace {

constexpr std::chrono::milliseconds kWatchdogPeriod{20};
// SQLSTATEs of a schema that lacks what this build uses.
constexpr const char* kUndefinedTable = "42P01";
constexpr const char* kUndefinedColumn = "42703";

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
      poll_timer_(io),
      watchdog_timer_(io),
      feedback_timer_(io),
      sweep_timer_(io),
      odometry_(validator_.kinematics()),
      last_db_ok_(std::chrono::steady_clock::now()),
      robot_payload_(std::to_string(options_.robot_id)) {}

LowerDaemon::~LowerDaemon() {
  stop();
}

void LowerDaemon::start() {
  running_ = true;
  if (!records_) records_.emplace(options_.dsn, options_.robot_id);
  record_event("started", "polling every " + std::to_string(options_.poll_period.count()) +
                              (options_.notify ? " ms, woken by NOTIFY; " : " ms, NOTIFY off; ") +
                              signing_summary(validator_.signing()));
  last_db_ok_ = std::chrono::steady_clock::now();
  schedule_poll(std::chrono::milliseconds(0));
  schedule_sweep();
  on_watchdog();
  if (options_.feedback_period.count() > 0) flush_feedback();
}

void LowerDaemon::stop() {
  if (!running_) return;
  running_ = false;
  poll_timer_.cancel();
  watchdog_timer_.cancel();
  feedback_timer_.cancel();
  sweep_timer_.cancel();
  if (notify_socket_) {
    notify_socket_->cancel();
    notify_socket_->close();
    notify_socket_.reset();
  }
  output_.stop();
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
  c.superseded += superseded_stored_;
  if (records_) {
    const RecordWriterStats stats = records_->stats();
    c.superseded += stats.superseded_rows + stats.late_rows;
  }
  return c;
}

void LowerDaemon::schedule_poll(std::chrono::milliseconds delay) {
  poll_timer_.expires_after(delay);
  poll_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    poll();
    schedule_poll(options_.poll_period);
  });
}

void LowerDaemon::check_login() {
  const LoginCheck check = lower::check_login(*conn_);
  if (const std::optional<std::string> refusal = login_refusal(check, options_.robot_id)) {
    drop_connection(*refusal);
    throw cli::UsageError(*refusal);
  }
  if (!check.mapped_robot && !login_warned_) {
    login_warned_ = true;
    spdlog::warn(
        "login {0} is no robot's login and bypasses row-level security: it could read and ack "
        "any robot's commands; give robot {1} a login of its own (relay-db add-login robot NAME "
        "--robot {1})",
        check.login, options_.robot_id);
  }
}

bool LowerDaemon::ensure_connected() {
  if (store_ && conn_ && conn_->ok()) return true;
  try {
    conn_.emplace(options_.dsn);
    check_login();
    store_.emplace(*conn_, options_.robot_id);
    const std::int64_t acked = store_->last_handled_seq();
    if (!cursor_) cursor_.emplace(acked);
    cursor_->raise_floor(acked);
    if (options_.notify) {
      conn_->listen(db::kCommandsChannel);
      arm_notify();
    }
    spdlog::info("connected to {} as {}; last handled seq {}", conn_->redacted_dsn(), conn_->user(),
                 cursor_->floor());
    queue_sweep();
    return true;
  } catch (const db::DbError& e) {
    if (e.sqlstate() == kUndefinedTable || e.sqlstate() == kUndefinedColumn) {
      // Reachable, but older than this relay-lower: retrying cannot help, and moving without
      // acks or history is not an option. The caller's run_main turns this into exit 1.
      drop_connection(e.what());
      throw std::runtime_error("the database's schema is older than relay-lower (" +
                               db::one_line(e.what()) + "): run relay-db migrate");
    }
    drop_connection(e.what());
    return false;
  }
}

void LowerDaemon::drop_connection(const std::string& why) {
  ++counters_.db_errors;
  if (store_ || counters_.db_errors == 1) spdlog::warn("database: {}", why);
  if (notify_socket_) {
    notify_socket_->cancel();
    notify_socket_->close();
    notify_socket_.reset();
  }
  store_.reset();
  conn_.reset();
}

void LowerDaemon::arm_notify() {
  if (notify_socket_) {
    notify_socket_->cancel();
    notify_socket_->close();
  }
  // A duplicate descriptor: libpq keeps ownership of its socket. A fresh registration each time,
  // because libpq reads the socket itself and an edge-triggered wait could miss data it left.
  notify_socket_.emplace(io_, ::dup(conn_->socket()));
  notify_socket_->async_wait(boost::asio::posix::stream_descriptor::wait_read,
                             [this](const boost::system::error_code& ec) {
                               if (ec || !running_ || !conn_) return;
                               // The command first, the re-registration after: this is the
                               // latency path from a commit to the wheels.
                               if (take_notifications()) poll();
                               if (running_ && conn_ && notify_socket_) arm_notify();
                             });
}

bool LowerDaemon::take_notifications() {
  bool ours = false;
  try {
    while (auto n = conn_->next_notification()) {
      ++counters_.notifications;
      ours = ours || n->payload == robot_payload_;
    }
  } catch (const db::DbError& e) {
    drop_connection(e.what());
    return false;
  }
  return ours;
}

void LowerDaemon::drain_notifications() {
  if (take_notifications()) {
    // Poll again soon; the periodic poll stays scheduled as the guaranteed path.
    boost::asio::post(io_, [this] {
      if (running_) poll();
    });
  }
}

void LowerDaemon::poll() {
  ++counters_.polls;
  if (!ensure_connected()) return;
  try {
    flush_acks();
    const bool more = read_commands();
    flush_acks();
    if (more && !continuation_posted_) {
      // The next turn at once, not after a poll period, but after whatever else the loop holds
      // (CAN frames, the heartbeat, the watchdog).
      continuation_posted_ = true;
      boost::asio::post(io_, [this] {
        continuation_posted_ = false;
        if (running_) poll();
      });
    }
    // A notification that arrived while this poll ran may announce a commit the fetch did not
    // see yet: drain_notifications() polls again for it rather than dropping it.
    drain_notifications();
  } catch (const db::ConnectionError& e) {
    drop_connection(e.what());
  } catch (const db::DbError& e) {
    // A statement the server refused (e.g. privileges): not a connection problem, but the
    // robot cannot make progress either, so it is logged every time.
    ++counters_.db_errors;
    spdlog::error("poll: {}", e.what());
  }
}

bool LowerDaemon::read_commands() {
  int budget = std::max(options_.rows_per_turn, options_.fetch_limit);
  while (true) {
    FetchedCommands fetched =
        store_->fetch(cursor_->floor(), cursor_->handled(), options_.fetch_limit);
    const TimePoint received_at = system_now();
    last_db_ok_ = std::chrono::steady_clock::now();
    if (stopped_for_db_) {
      spdlog::info("database reachable again");
      record_event("database_back", "wheels move again on the next valid command");
      stopped_for_db_ = false;
    }
    BatchPlan plan = plan_batch(validator_, fetched.rows, cursor_->floor(), fetched.db_now);
    const bool more =
        cursor_->record_batch(fetched.rows, plan.execute.has_value(), options_.fetch_limit);
    handle_plan(std::move(plan), received_at, fetched.db_now);
    budget -= static_cast<int>(fetched.rows.size());
    if (!more || budget <= 0) return more;
  }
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
    if (store_) queue_sweep();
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

#include "relay/lower/lower_daemon.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <boost/asio/post.hpp>
#include <stdexcept>

#include "relay/db/command_sql.hpp"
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
      odometry_(validator_.kinematics()),
      last_db_ok_(std::chrono::steady_clock::now()),
      robot_payload_(std::to_string(options_.robot_id)) {}

LowerDaemon::~LowerDaemon() {
  stop();
}

void LowerDaemon::start() {
  running_ = true;
  if (!records_) records_.emplace(options_.dsn, options_.robot_id);
  record_event(
      "started",
      options_.notify
          ? "polling every " + std::to_string(options_.poll_period.count()) + " ms, woken by NOTIFY"
          : "polling every " + std::to_string(options_.poll_period.count()) + " ms, NOTIFY off");
  last_db_ok_ = std::chrono::steady_clock::now();
  schedule_poll(std::chrono::milliseconds(0));
  on_watchdog();
  if (options_.feedback_period.count() > 0) flush_feedback();
}

void LowerDaemon::stop() {
  if (!running_) return;
  running_ = false;
  poll_timer_.cancel();
  watchdog_timer_.cancel();
  feedback_timer_.cancel();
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
  records_.reset();
}

void LowerDaemon::schedule_poll(std::chrono::milliseconds delay) {
  poll_timer_.expires_after(delay);
  poll_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    poll();
    schedule_poll(options_.poll_period);
  });
}

bool LowerDaemon::ensure_connected() {
  if (store_ && conn_ && conn_->ok()) return true;
  try {
    conn_.emplace(options_.dsn);
    store_.emplace(*conn_, options_.robot_id);
    const std::int64_t acked = store_->last_handled_seq();
    if (acked > last_seq_) last_seq_ = acked;
    if (options_.notify) {
      conn_->listen(db::kCommandsChannel);
      arm_notify();
    }
    spdlog::info("connected to {} as {}; last handled seq {}", conn_->redacted_dsn(), conn_->user(),
                 last_seq_);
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
    FetchedCommands fetched = store_->fetch_after(last_seq_);
    const TimePoint received_at = system_now();
    last_db_ok_ = std::chrono::steady_clock::now();
    if (stopped_for_db_) {
      spdlog::info("database reachable again");
      record_event("database_back", "wheels move again on the next valid command");
      stopped_for_db_ = false;
    }
    if (!fetched.rows.empty()) {
      handle_plan(plan_poll(validator_, fetched.rows, last_seq_, fetched.db_now), received_at,
                  fetched.db_now);
      flush_acks();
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

void LowerDaemon::handle_plan(PollPlan plan, TimePoint received_at, TimePoint db_now) {
  for (const PlannedAck& a : plan.acks) {
    pending_acks_.push_back({a.seq, a.status, a.reason, received_at, std::nullopt});
    switch (a.status) {
      case AckStatus::kRejected:
        ++counters_.rejected;
        spdlog::warn("seq {} rejected: {}", a.seq, a.reason);
        break;
      case AckStatus::kExpired:
        ++counters_.expired;
        break;
      case AckStatus::kSuperseded:
        ++counters_.superseded;
        break;
      case AckStatus::kExecuted:
        break;
    }
  }
  last_seq_ = plan.last_seq;
  if (!plan.execute) return;
  const AcceptedCommand& cmd = *plan.execute;
  if (cmd.fault_reset) {
    // The wheels stay stopped; the ack waits for the drives' answer and goes out with the next
    // poll's acks.
    lease_deadline_.reset();
    output_.stop();
    const std::int64_t seq = cmd.command.seq;
    output_.reset_faults([this, seq, received_at](bool ok, std::string detail) {
      pending_acks_.push_back({seq, ok ? AckStatus::kExecuted : AckStatus::kRejected,
                               ok ? detail : "fault reset failed: " + detail, received_at,
                               ok ? std::optional(system_now()) : std::nullopt});
      if (ok) {
        ++counters_.executed;
      } else {
        ++counters_.rejected;
      }
      spdlog::info("seq {} fault reset: {}", seq, ok ? "drives re-enabled" : detail);
      record_event("fault_reset", "seq " + std::to_string(seq) + ": " +
                                      (ok ? std::string("drives re-enabled") : detail));
    });
    return;
  }
  if (!output_.set_motor_rpm(cmd.motor_rpm)) {
    ++counters_.rejected;
    pending_acks_.push_back({cmd.command.seq, AckStatus::kRejected,
                             "drives cannot move: " + output_.status(), received_at, std::nullopt});
    spdlog::warn("seq {} not executed: {}", cmd.command.seq, output_.status());
    return;
  }
  const TimePoint executed_at = system_now();
  ++counters_.executed;
  // The lease runs on the robot's steady clock, measured from the database's clock, so clock
  // offsets between robot, host and database do not stretch or cut it.
  lease_deadline_ = std::chrono::steady_clock::now() + (cmd.command.expires_at - db_now);
  lease_seq_ = cmd.command.seq;
  std::string reason =
      cmd.scaled ? "scaled by " + std::to_string(cmd.scale_factor) + " to respect the motor limit"
                 : "";
  pending_acks_.push_back(
      {cmd.command.seq, AckStatus::kExecuted, std::move(reason), received_at, executed_at});
  spdlog::debug("seq {} executed: {} {}", cmd.command.seq, cmd.command.kind, cmd.command.mode_text);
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

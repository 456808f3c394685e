#include "relay/lower/lower_daemon.hpp"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <functional>

#include "relay/db/migrator.hpp"
#include "test_database.hpp"

namespace relay::lower {
namespace {

class RecordingOutput final : public MotionOutput {
 public:
  bool set_motor_rpm(const std::array<double, 4>& rpm) override {
    targets.push_back(rpm);
    return accept;
  }
  void stop() override { ++stops; }
  void reset_faults(std::function<void(bool, std::string)> done) override {
    ++resets;
    accept = true;
    done(true, "drives re-enabled");
  }
  int resets = 0;
  std::string status() const override { return accept ? "ok" : "drive 2 fault: EMCY 0x2310"; }

  std::vector<std::array<double, 4>> targets;
  int stops = 0;
  bool accept = true;
};

// Runs the loop until `done` holds; fails the test after `limit` (a safety net, not a timing
// requirement: every condition here is reached in well under a second on a quiet machine).
bool run_until(boost::asio::io_context& io, const std::function<bool()>& done,
               std::chrono::seconds limit = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    io.run_for(std::chrono::milliseconds(10));
    if (io.stopped()) io.restart();
  }
  return true;
}

void insert_command(db::Connection& conn, int robot, std::int64_t seq, const std::string& mode,
                    double speed, int ttl_ms = 2000) {
  db::Params p;
  p.add(robot).add(seq).add(std::int64_t{ttl_ms}).add(mode).add(speed);
  conn.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode, speed_mps) "
      "VALUES ($1, $2, clock_timestamp() + $3 * interval '1 ms', 'mode', $4, $5)",
      p);
}

std::int64_t ack_count(db::Connection& conn, int robot) {
  return conn.exec("SELECT count(*) FROM command_acks WHERE robot_id = $1", db::Params().add(robot))
      .int64(0, 0);
}

std::string ack_status(db::Connection& conn, int robot, std::int64_t seq) {
  db::Result r = conn.exec("SELECT status FROM command_acks WHERE robot_id = $1 AND seq = $2",
                           db::Params().add(robot).add(seq));
  return r.rows() ? std::string(r.text(0, 0)) : "none";
}

CommandValidator validator(int robot) {
  return CommandValidator(robot, CommandLimits{}, mecanum::MecanumKinematics{});
}

int sign(double v) {
  return v > 1e-9 ? 1 : (v < -1e-9 ? -1 : 0);
}

class LowerDaemonTest : public ::testing::Test {
 protected:
  LowerDaemonOptions options(int robot, const std::string& dsn) {
    LowerDaemonOptions o;
    o.robot_id = robot;
    o.dsn = dsn;
    return o;
  }
  testing::TestDatabase database_;
  boost::asio::io_context io_;
  RecordingOutput output_;
};

TEST_F(LowerDaemonTest, RunsTheNewestValidCommandAndAcksEveryRowAsTheExecutorRole) {
  db::Connection admin = database_.connect();
  const std::string login = "robot3_" + testing::unique_suffix();
  admin.exec("CREATE ROLE " + login + " LOGIN IN ROLE relay_executor");
  admin.exec("INSERT INTO robot_logins VALUES ($1, 3)", db::Params().add(login));
  insert_command(admin, 3, 1, "forward", 0.2);
  insert_command(admin, 3, 2, "left", 0.2);
  insert_command(admin, 3, 3, "moonwalk", 0.2);
  insert_command(admin, 4, 1, "forward", 0.2);  // another robot's: invisible to this one

  LowerDaemon daemon(io_, options(3, database_.dsn() + " user=" + login), validator(3), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 3) == 3; }));
  daemon.stop();

  EXPECT_EQ(ack_status(admin, 3, 1), "superseded");
  EXPECT_EQ(ack_status(admin, 3, 2), "executed");
  EXPECT_EQ(ack_status(admin, 3, 3), "rejected");
  EXPECT_EQ(ack_count(admin, 4), 0);
  ASSERT_EQ(output_.targets.size(), 1u);
  const std::array<int, 4> left = mecanum::table1_signs(MovementMode::kLeft);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(sign(output_.targets[0][m]), left[m]) << m;
  EXPECT_EQ(admin
                .exec("SELECT count(*) FROM command_acks WHERE seq = 2 AND executed_at IS NOT "
                      "NULL AND received_at >= (SELECT issued_at FROM commands WHERE robot_id = "
                      "3 AND seq = 2)")
                .int64(0, 0),
            1);
  admin.exec("DROP OWNED BY " + login);
  admin.exec("DROP ROLE " + login);
}

TEST_F(LowerDaemonTest, NotifyWakesTheRobotLongBeforeTheNextPoll) {
  db::Connection admin = database_.connect();
  LowerDaemonOptions o = options(1, database_.dsn());
  o.poll_period = std::chrono::minutes(10);  // only NOTIFY can deliver within this test
  LowerDaemon daemon(io_, o, validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.database_ok(); }));
  insert_command(admin, 1, 1, "clockwise", 0.1);
  ASSERT_TRUE(run_until(io_, [&] { return !output_.targets.empty(); }));
  EXPECT_GE(daemon.counters().notifications, 1);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  EXPECT_EQ(ack_status(admin, 1, 1), "executed");
}

TEST_F(LowerDaemonTest, PollingAloneWorksWhenNotifyIsOff) {
  db::Connection admin = database_.connect();
  LowerDaemonOptions o = options(1, database_.dsn());
  o.notify = false;
  LowerDaemon daemon(io_, o, validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.database_ok(); }));
  insert_command(admin, 1, 1, "backward", 0.1);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  EXPECT_EQ(daemon.counters().notifications, 0);
  EXPECT_GE(daemon.counters().polls, 2);
}

TEST_F(LowerDaemonTest, LastHandledSeqSurvivesARestartSoNothingReplays) {
  db::Connection admin = database_.connect();
  insert_command(admin, 1, 1, "forward", 0.2, 60000);
  {
    LowerDaemon first(io_, options(1, database_.dsn()), validator(1), output_);
    first.start();
    ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  }
  RecordingOutput second_output;
  LowerDaemon second(io_, options(1, database_.dsn()), validator(1), second_output);
  second.start();
  ASSERT_TRUE(run_until(io_, [&] { return second.last_handled_seq() == 1; }));
  insert_command(admin, 1, 2, "right", 0.2);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 2; }));
  ASSERT_EQ(second_output.targets.size(), 1u);  // seq 2 only; seq 1 never ran again
  EXPECT_EQ(sign(second_output.targets[0][0]), mecanum::table1_signs(MovementMode::kRight)[0]);
}

TEST_F(LowerDaemonTest, WheelsStopWhenTheLeaseExpiresWithoutASuccessor) {
  db::Connection admin = database_.connect();
  LowerDaemon daemon(io_, options(1, database_.dsn()), validator(1), output_);
  daemon.start();
  insert_command(admin, 1, 1, "forward", 0.2, 300);
  ASSERT_TRUE(run_until(io_, [&] { return !output_.targets.empty(); }));
  ASSERT_TRUE(run_until(io_, [&] { return daemon.counters().watchdog_stops == 1; }));
  EXPECT_GE(output_.stops, 1);
  // The reason is in the robot's history too.
  ASSERT_TRUE(run_until(io_, [&] {
    return admin.exec("SELECT count(*) FROM robot_events WHERE event = 'lease_expired'")
               .int64(0, 0) == 1;
  }));
  EXPECT_EQ(admin.exec("SELECT detail FROM robot_events WHERE event = 'lease_expired'").text(0, 0),
            "seq 1 ran out without a successor: wheels stopped");
  daemon.stop();
  EXPECT_EQ(
      admin.exec("SELECT string_agg(event, ',' ORDER BY \"time\") FROM robot_events").text(0, 0),
      "started,lease_expired,stopped");
}

TEST_F(LowerDaemonTest, DrivesThatCannotMoveTurnTheCommandIntoARejection) {
  db::Connection admin = database_.connect();
  output_.accept = false;
  LowerDaemon daemon(io_, options(1, database_.dsn()), validator(1), output_);
  daemon.start();
  insert_command(admin, 1, 1, "forward", 0.2);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  EXPECT_EQ(ack_status(admin, 1, 1), "rejected");
  EXPECT_NE(std::string(admin.exec("SELECT reason FROM command_acks").text(0, 0)).find("EMCY"),
            std::string::npos);
}

TEST_F(LowerDaemonTest, AFaultResetCommandReEnablesTheDrivesAndIsAckedWhenTheyAnswer) {
  db::Connection admin = database_.connect();
  output_.accept = false;  // a latched fault
  LowerDaemon daemon(io_, options(1, database_.dsn()), validator(1), output_);
  daemon.start();
  insert_command(admin, 1, 1, "forward", 0.2);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  EXPECT_EQ(ack_status(admin, 1, 1), "rejected");
  admin.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind) "
      "VALUES (1, 2, clock_timestamp() + interval '2 s', 'fault_reset')");
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 2; }));
  EXPECT_EQ(ack_status(admin, 1, 2), "executed");
  EXPECT_EQ(output_.resets, 1);
  insert_command(admin, 1, 3, "forward", 0.2);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 3; }));
  EXPECT_EQ(ack_status(admin, 1, 3), "executed");
}

TEST_F(LowerDaemonTest, MotorFeedbackIsRecordedAsHistory) {
  db::Connection admin = database_.connect();
  LowerDaemonOptions o = options(1, database_.dsn());
  o.feedback_period = std::chrono::milliseconds(50);
  LowerDaemon daemon(io_, o, validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.database_ok(); }));
  for (int wheel = 1; wheel <= 4; ++wheel) {
    daemon.record_feedback(wheel, 100.0 * wheel, 100.0 * wheel, 0x0637, std::nullopt, "");
  }
  ASSERT_TRUE(run_until(
      io_, [&] { return admin.exec("SELECT count(*) FROM motor_feedback").int64(0, 0) == 4; }));
  EXPECT_EQ(admin.exec("SELECT velocity_rpm FROM motor_feedback WHERE wheel = 3").float64(0, 0),
            300.0);
}

TEST_F(LowerDaemonTest, OdometryFromTheWheelReportsIsRecorded) {
  db::Connection admin = database_.connect();
  LowerDaemonOptions o = options(1, database_.dsn());
  o.feedback_period = std::chrono::milliseconds(50);
  LowerDaemon daemon(io_, o, validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.database_ok(); }));
  // The drives report forward at 0.2 m/s, one wheel after the other, as TPDOs arrive.
  const auto rpm = mecanum::MecanumKinematics{}.inverse(Twist{0.2, 0.0, 0.0})->speeds.motor_rpm;
  auto moved = [&] {
    return admin.exec("SELECT count(*) FROM odometry WHERE robot_id = 1 AND x_m > 0.02")
               .int64(0, 0) > 0;
  };
  ASSERT_TRUE(run_until(io_, [&] {
    for (int wheel = 1; wheel <= 4; ++wheel) {
      daemon.record_feedback(wheel, rpm[static_cast<std::size_t>(wheel - 1)], std::nullopt, 0x0637,
                             std::nullopt, "");
    }
    return moved();
  }));
  db::Result last = admin.exec(
      "SELECT y_m, theta_rad, vx_mps, vy_mps, wz_radps FROM odometry WHERE robot_id = 1 "
      "ORDER BY \"time\" DESC LIMIT 1");
  EXPECT_NEAR(last.float64(0, 0), 0.0, 1e-9);
  EXPECT_NEAR(last.float64(0, 1), 0.0, 1e-9);
  EXPECT_NEAR(last.float64(0, 2), 0.2, 1e-9);
  EXPECT_NEAR(last.float64(0, 3), 0.0, 1e-9);
  EXPECT_NEAR(last.float64(0, 4), 0.0, 1e-9);
}

TEST(LowerDaemonOutage, WheelsStopWhenTheDatabaseGoesAwayAndCommandsResumeAfter) {
  testing::PrivateCluster cluster;
  {
    db::Connection c(cluster.dsn());
    db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(c);
  }
  boost::asio::io_context io;
  RecordingOutput output;
  LowerDaemonOptions o;
  o.robot_id = 1;
  o.dsn = cluster.dsn();
  o.db_timeout = std::chrono::milliseconds(300);
  LowerDaemon daemon(io, o, validator(1), output);
  daemon.start();
  {
    db::Connection admin(cluster.dsn());
    insert_command(admin, 1, 1, "forward", 0.2, 8000);
  }
  ASSERT_TRUE(run_until(io, [&] { return output.targets.size() == 1; }));
  ASSERT_EQ(cluster.run("stop"), 0);
  ASSERT_TRUE(run_until(io, [&] { return daemon.counters().watchdog_stops >= 1; }));
  EXPECT_FALSE(daemon.database_ok());
  ASSERT_EQ(cluster.run("start"), 0);
  {
    db::Connection admin(cluster.dsn());
    insert_command(admin, 1, 2, "stop", 0.0);
  }
  ASSERT_TRUE(run_until(io, [&] { return output.targets.size() == 2; }));
  db::Connection admin(cluster.dsn());
  ASSERT_TRUE(run_until(io, [&] { return ack_count(admin, 1) == 2; }));
  // What happened during the outage is stored once the database is back, in order.
  ASSERT_TRUE(run_until(io, [&] {
    return admin.exec("SELECT count(*) FROM robot_events WHERE event = 'database_back'")
               .int64(0, 0) == 1;
  }));
  EXPECT_EQ(admin
                .exec("SELECT string_agg(event, ',' ORDER BY \"time\") FROM robot_events "
                      "WHERE event LIKE 'database%'")
                .text(0, 0),
            "database_lost,database_back");
  daemon.stop();
}

}  // namespace
}  // namespace relay::lower

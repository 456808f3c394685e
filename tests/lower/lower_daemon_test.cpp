#include "relay/lower/lower_daemon.hpp"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <functional>

#include "relay/cli/cli.hpp"
#include "relay/db/migrator.hpp"
#include "relay/signing/key_files.hpp"
#include "relay/time_text.hpp"
#include "run_until.hpp"
#include "stored_acks.hpp"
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
using relay::test::run_until;

void insert_command(db::Connection& conn, int robot, std::int64_t seq, const std::string& mode,
                    double speed, int ttl_ms = 2000) {
  db::Params p;
  p.add(robot).add(seq).add(std::int64_t{ttl_ms}).add(mode).add(speed);
  conn.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode, speed_mps) "
      "VALUES ($1, $2, clock_timestamp() + $3 * interval '1 ms', 'mode', $4, $5)",
      p);
}

// Seqs 1..count of `robot`, all `mode` at 0.2 m/s and valid for 5 s, in one statement.
void insert_backlog(db::Connection& conn, int robot, int count, const std::string& mode) {
  conn.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode, speed_mps) "
      "SELECT $1::int, s, clock_timestamp() + interval '5 s', 'mode', $3::text, 0.2 "
      "FROM generate_series(1, $2::int) AS s",
      db::Params().add(robot).add(count).add(mode));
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

// These tests insert unsigned rows as the owner; signed ones have tests of their own.
CommandValidator validator(int robot) {
  SigningPolicy unsigned_ok;
  unsigned_ok.require_signatures = false;
  return CommandValidator(robot, CommandLimits{}, mecanum::MecanumKinematics{},
                          std::move(unsigned_ok));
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

using testing::acks_of;

std::string reason_of(db::Connection& admin, int robot, std::int64_t seq) {
  db::Result r = admin.exec("SELECT reason FROM command_acks WHERE robot_id = $1 AND seq = $2",
                            db::Params().add(robot).add(seq));
  return r.rows() ? std::string(r.text(0, 0)) : "(no ack)";
}

// A tampered database: the CHECK constraints of schema/006 dropped, so rows the schema would
// refuse can be stored, as an owner (or an attacker with the owner's login) could.
void drop_command_checks(db::Connection& admin) {
  for (const char* check :
       {"commands_times_finite", "commands_lease_positive", "commands_lease_bounded",
        "commands_times_plausible", "commands_numbers_finite", "commands_text_bounded",
        "commands_signature_shape"}) {
    admin.exec(std::string("ALTER TABLE commands DROP CONSTRAINT ") + check);
  }
}

// Issue 10, defect 1: as the writer could insert it before schema/006. The lifetime wrapped to a
// negative number, the lease deadline wrapped again, and the robot drove without a time limit.
TEST_F(LowerDaemonTest, TheLeaseBypassRowIsRejectedAndNothingMoves) {
  db::Connection admin = database_.connect();
  drop_command_checks(admin);
  LowerDaemon daemon(io_, options(1, database_.dsn()), validator(1), output_);
  daemon.start();
  admin.exec(
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode, speed_mps) "
      "VALUES (1, 1, '4713-01-01 BC', '294000-01-01', 'mode', 'forward', 0.2)");
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  EXPECT_EQ(ack_status(admin, 1, 1), "rejected");
  EXPECT_NE(reason_of(admin, 1, 1).find("not representable"), std::string::npos)
      << reason_of(admin, 1, 1);
  EXPECT_TRUE(output_.targets.empty());
}

// Issue 10, defect 2: rows whose times do not convert to bigint (infinite, or beyond int64
// microseconds), NaN speeds and oversized text made every fetch fail; the robot never read a
// row after them. Each is now acked rejected by seq and the next command runs.
TEST_F(LowerDaemonTest, PoisonRowsAreRejectedOneByOneAndTheRobotGoesOn) {
  db::Connection admin = database_.connect();
  drop_command_checks(admin);
  LowerDaemon daemon(io_, options(1, database_.dsn()), validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.database_ok(); }));
  const std::string insert =
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode, speed_mps, rule) "
      "VALUES (1, $1, $2::timestamptz, $3::timestamptz, 'mode', 'forward', $4::float8, $5)";
  // Valid times, so that the reason is about the value under test.
  const std::string fresh = to_timestamptz(now_us());
  const std::string fresh_expiry = to_timestamptz(now_us() + std::chrono::seconds(3));
  struct Poison {
    std::string issued;
    std::string expires;
    const char* speed;
    std::string rule;
    const char* reason;
  };
  const std::vector<Poison> poison{
      {fresh, "infinity", "0.2", "", "expires_at is not a representable time"},
      {"-infinity", fresh_expiry, "0.2", "", "issued_at is not a representable time"},
      {fresh, "294276-12-31", "0.2", "", "expires_at is not a representable time"},
      {fresh, fresh_expiry, "NaN", "", "speed_mps nan is not a finite"},
      {fresh, fresh_expiry, "-Infinity", "", "speed_mps -inf is not a finite"},
      {fresh, fresh_expiry, "0.2", std::string(10000, 'x'), "rule is longer than 200 bytes"},
  };
  std::int64_t seq = 0;
  for (const Poison& p : poison) {
    admin.exec(insert,
               db::Params().add(++seq).add(p.issued).add(p.expires).add(p.speed).add(p.rule));
  }
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == seq; })) << acks_of(admin, 1);
  for (std::int64_t s = 1; s <= seq; ++s) {
    EXPECT_EQ(ack_status(admin, 1, s), "rejected") << "seq " << s;
    EXPECT_NE(reason_of(admin, 1, s).find(poison[static_cast<std::size_t>(s - 1)].reason),
              std::string::npos)
        << "seq " << s << ": " << reason_of(admin, 1, s);
  }
  EXPECT_TRUE(output_.targets.empty());
  insert_command(admin, 1, seq + 1, "left", 0.2);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == seq + 1; }));
  EXPECT_EQ(ack_status(admin, 1, seq + 1), "executed");
  EXPECT_EQ(output_.targets.size(), 1u);
  EXPECT_EQ(daemon.counters().db_errors, 0);
}

// Issue 10, defect 5: a backlog with no valid row is read in bounded turns, each posted at once
// (the poll period here is ten minutes: only the continuation can finish it).
TEST_F(LowerDaemonTest, ABacklogWithoutAValidRowIsReadInTurnsWithoutWaitingForAPoll) {
  db::Connection admin = database_.connect();
  insert_backlog(admin, 1, 2000, "moonwalk");
  LowerDaemonOptions o = options(1, database_.dsn());
  o.poll_period = std::chrono::minutes(10);
  o.notify = false;
  LowerDaemon daemon(io_, o, validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.last_handled_seq() == 2000; }));
  daemon.stop();
  EXPECT_EQ(ack_count(admin, 1), 2000);
  EXPECT_EQ(admin.exec("SELECT count(*) FROM command_acks WHERE status = 'rejected'").int64(0, 0),
            2000);
  EXPECT_GE(daemon.counters().polls, 4);  // 512 rows a turn
  EXPECT_EQ(daemon.counters().rejected, 2000);
}

TEST_F(LowerDaemonTest, ABacklogIsSupersededInOneRangeByTheNewestValidRow) {
  db::Connection admin = database_.connect();
  insert_backlog(admin, 1, 3000, "forward");
  insert_command(admin, 1, 3001, "stop", 0.0);
  insert_command(admin, 1, 3002, "moonwalk", 0.2);
  LowerDaemon daemon(io_, options(1, database_.dsn()), validator(1), output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 3002; }));
  daemon.stop();
  EXPECT_EQ(ack_status(admin, 1, 3002), "rejected");
  EXPECT_EQ(ack_status(admin, 1, 3001), "executed");
  EXPECT_EQ(admin
                .exec("SELECT count(*) FROM command_acks WHERE status = 'superseded' AND "
                      "reason = 'superseded by seq 3001'")
                .int64(0, 0),
            3000);
  ASSERT_EQ(output_.targets.size(), 1u);  // only the stop ever reached the drives
  EXPECT_EQ(output_.targets[0], (std::array<double, 4>{0.0, 0.0, 0.0, 0.0}));
  EXPECT_EQ(daemon.counters().superseded, 3000);
}

// Issue 10, defect 3: a row committed below seqs already handled is acked by the sweep.
TEST_F(LowerDaemonTest, ARowCommittedLateBelowTheHandledSeqsIsSweptAndAckedSuperseded) {
  db::Connection admin = database_.connect();
  LowerDaemonOptions o = options(1, database_.dsn());
  o.late_row_sweep_period = std::chrono::milliseconds(100);
  LowerDaemon daemon(io_, o, validator(1), output_);
  daemon.start();
  insert_command(admin, 1, 1, "forward", 0.2);
  insert_command(admin, 1, 3, "left", 0.2);
  // Both acks stored, not only decided: the record writer stores them on its own thread, and a
  // range ack still to run would cover a row committed meanwhile ("superseded by seq 3").
  ASSERT_TRUE(
      run_until(io_, [&] { return daemon.last_handled_seq() == 3 && ack_count(admin, 1) == 2; }));
  // As the owner could, bypassing issue_command and its seq order.
  admin.exec("ALTER TABLE commands DISABLE TRIGGER commands_seq_increasing");
  insert_command(admin, 1, 2, "backward", 0.2);
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 3; })) << acks_of(admin, 1);
  EXPECT_EQ(ack_status(admin, 1, 2), "superseded");
  EXPECT_EQ(reason_of(admin, 1, 2), "committed after seq 3 had been handled");
  const auto backward = mecanum::MecanumKinematics{}
                            .motor_rpm_for_mode(MovementMode::kBackward, 0.2)
                            ->speeds.motor_rpm;
  for (const auto& t : output_.targets) EXPECT_NE(t, backward) << "the late row ran";
  EXPECT_LE(output_.targets.size(), 2u);
}

// Signed rows through the real fetch: times, numbers and the signature bytes come back exactly
// as signed, and a row changed in the database does not verify.
TEST_F(LowerDaemonTest, ASignedRowRunsAndTheSameRowChangedInTheDatabaseDoesNot) {
  db::Connection admin = database_.connect();
  const signing::KeyPair key = signing::generate_key_pair("host-test");
  SigningPolicy policy;
  policy.verifier.add_key(key.key_id, key.public_key);
  LowerDaemon daemon(io_, options(1, database_.dsn()),
                     CommandValidator(1, {}, mecanum::MecanumKinematics{}, std::move(policy)),
                     output_);
  daemon.start();
  ASSERT_TRUE(run_until(io_, [&] { return daemon.database_ok(); }));
  const std::int64_t db_now =
      admin.exec("SELECT trunc(extract(epoch FROM clock_timestamp()) * 1000000)::bigint")
          .int64(0, 0);
  auto issue = [&](std::int64_t seq, Twist twist) {
    Command c;
    c.robot_id = 1;
    c.seq = seq;
    c.issued_at = TimePoint(std::chrono::microseconds(db_now));
    c.expires_at = c.issued_at + std::chrono::seconds(3);
    c.kind = "twist";
    c.twist = twist;
    c.rule = "test.signed";
    c = as_stored(c);
    signing::CommandSigner(key.key_id, key.secret_key).sign_in_place(c);
    std::string hex;
    for (std::uint8_t b : c.signature) {
      static constexpr char kDigits[] = "0123456789abcdef";
      hex += kDigits[b >> 4];
      hex += kDigits[b & 15];
    }
    admin.exec(
        "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, vx_mps, vy_mps, "
        "wz_radps, rule, key_id, signature) VALUES (1, $1, 'epoch'::timestamptz + $2::bigint * "
        "interval '1 microsecond', 'epoch'::timestamptz + $3::bigint * interval '1 microsecond', "
        "'twist', $4, $5, $6, $7, $8, decode($9, 'hex'))",
        db::Params()
            .add(seq)
            .add(c.issued_at.time_since_epoch().count())
            .add(c.expires_at.time_since_epoch().count())
            .add(twist.vx_mps)
            .add(twist.vy_mps)
            .add(twist.wz_radps)
            .add(c.rule)
            .add(c.key_id)
            .add(hex));
  };
  // Numbers that need all seventeen digits to come back exactly.
  issue(1, {0.1 + 0.2, -1.0 / 3.0, 0.7});
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 1; }));
  EXPECT_EQ(ack_status(admin, 1, 1), "executed") << reason_of(admin, 1, 1);
  // Changed before it commits: the fetch runs on a thread of its own and may read any commit.
  admin.exec("BEGIN");
  issue(2, {0.1, 0.0, 0.0});
  admin.exec("UPDATE commands SET vx_mps = 0.5 WHERE robot_id = 1 AND seq = 2");
  admin.exec("COMMIT");
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 2; }));
  EXPECT_EQ(ack_status(admin, 1, 2), "rejected");
  EXPECT_NE(reason_of(admin, 1, 2).find("bad signature"), std::string::npos);
  admin.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode, speed_mps) "
      "VALUES (1, 3, clock_timestamp() + interval '2 s', 'mode', 'stop', 0)");
  ASSERT_TRUE(run_until(io_, [&] { return ack_count(admin, 1) == 3; }));
  EXPECT_EQ(reason_of(admin, 1, 3), "unsigned command");
  EXPECT_EQ(output_.targets.size(), 1u);
}

// Issue 10, item 8: a relay-lower whose --robot-id does not match its login used to exit 0 after
// a stream of row-level-security errors. It refuses at connect, naming the fix.
TEST_F(LowerDaemonTest, ALoginForAnotherRobotOrForNoRobotIsRefusedAtConnect) {
  db::Connection admin = database_.connect();
  const std::string robot8 = "robot8_" + testing::unique_suffix();
  const std::string nobody = "nobody_" + testing::unique_suffix();
  admin.exec("SELECT relay_provision_login($1, 'robot', 8)", db::Params().add(robot8));
  admin.exec("CREATE ROLE " + nobody + " LOGIN");
  for (const auto& [login, expected] : std::vector<std::pair<std::string, std::string>>{
           {robot8, "login " + robot8 + " speaks for robot 8, not --robot-id 7"},
           {nobody, "login " + nobody + " is not a robot login: run relay-db add-login"}}) {
    boost::asio::io_context io;
    LowerDaemon daemon(io, options(7, database_.dsn() + " user=" + login), validator(7), output_);
    daemon.start();
    try {
      run_until(
          io, [] { return false; }, std::chrono::seconds(10));
      ADD_FAILURE() << login << " was accepted";
    } catch (const cli::UsageError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(expected, 0), 0u) << e.what();
    }
  }
  // The robot's own login is fine.
  boost::asio::io_context io;
  LowerDaemon daemon(io, options(8, database_.dsn() + " user=" + robot8), validator(8), output_);
  daemon.start();
  EXPECT_TRUE(run_until(io, [&] { return daemon.database_ok(); }));
  daemon.stop();
  for (const std::string& login : {robot8, nobody}) {
    admin.exec("DROP OWNED BY " + login);
    admin.exec("DROP ROLE " + login);
  }
}

}  // namespace
}  // namespace relay::lower

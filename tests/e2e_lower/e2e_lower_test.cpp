// relay-lower end to end: command rows in PostgreSQL, the real daemon, CANopen over an SLCAN
// adapter emulated by relay-sim-drive on a pseudo-terminal, and motor feedback back in the
// database. Deadlines below are safety nets for a loaded machine, never assertions on speed.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <vector>

#include "chart_png.hpp"
#include "command_latency.hpp"
#include "lower_rig.hpp"
#include "process.hpp"
#include "relay/db/transaction.hpp"
#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/movement_mode.hpp"
#include "test_database.hpp"
#include "wait_for.hpp"

namespace relay::e2e {
namespace {

using std::chrono::milliseconds;

constexpr milliseconds kFaultLimit{12000};

// Table 1 of the mobile-robot paper, motors 1..4 (the specification these tests check against).
constexpr std::array<int, 4> kLeftSigns{+1, -1, -1, +1};
constexpr std::array<int, 4> kClockwiseSigns{+1, -1, +1, -1};
constexpr std::array<int, 4> kForwardSigns{+1, +1, +1, +1};
constexpr double kStoppedToleranceRpm = 1.0;

std::array<double, 4> mode_rpm(MovementMode mode, double speed_mps) {
  const auto result = mecanum::MecanumKinematics{}.motor_rpm_for_mode(mode, speed_mps);
  if (!result) throw std::invalid_argument("no wheel speeds for that mode and speed");
  return result->speeds.motor_rpm;
}

// The drives ramp to a target and report it as an integer, so "reached" allows rounding.
double tolerance_for(const std::array<double, 4>& rpm) {
  double largest = 0.0;
  for (double v : rpm) largest = std::max(largest, std::fabs(v));
  return std::max(2.0, 0.01 * largest);
}

int sign_of(double v, double dead_band) {
  return v > dead_band ? 1 : (v < -dead_band ? -1 : 0);
}

std::array<int, 4> observed_signs(const WheelState& state, double dead_band) {
  std::array<int, 4> signs{};
  for (std::size_t i = 0; i < state.size(); ++i) {
    signs[i] = state[i] ? sign_of(state[i]->velocity_rpm, dead_band) : 0;
  }
  return signs;
}

struct FaultRow {
  int wheel = 0;
  int fault_code = 0;
  std::string fault_text;
  std::int64_t time_us = 0;
};

std::optional<FaultRow> first_fault_row(db::Connection& conn) {
  db::Result r = conn.exec(
      "SELECT wheel, fault_code, coalesce(fault_text, ''), "
      "(extract(epoch FROM \"time\") * 1000000)::bigint FROM motor_feedback "
      "WHERE robot_id = $1 AND fault_code IS NOT NULL ORDER BY \"time\" LIMIT 1",
      db::Params().add(kRobot));
  if (r.rows() == 0) return std::nullopt;
  return FaultRow{static_cast<int>(r.int64(0, 0)), static_cast<int>(r.int64(0, 1)),
                  std::string(r.text(0, 2)), r.int64(0, 3)};
}

std::int64_t expires_at_us(db::Connection& conn, std::int64_t seq) {
  return conn
      .exec(
          "SELECT (extract(epoch FROM expires_at) * 1000000)::bigint FROM commands "
          "WHERE robot_id = $1 AND seq = $2",
          db::Params().add(kRobot).add(seq))
      .int64(0, 0);
}

std::int64_t count_rows(db::Connection& conn, const std::string& table) {
  // The table name is one of ours, never input.
  return conn
      .exec("SELECT count(*) FROM " + table + " WHERE robot_id = $1", db::Params().add(kRobot))
      .int64(0, 0);
}

class LowerEndToEnd : public ::testing::Test {
 protected:
  // Expects `seq` to be acked executed and the wheels to reach the mode's Table 1 speeds.
  void expect_mode_reached(MovementMode mode, double speed_mps,
                           const std::array<int, 4>& table1_signs) {
    const TimePoint since = now();
    const std::int64_t seq = rig_.issue_mode(conn_, to_string(mode), speed_mps, milliseconds(3000));
    const auto ack = wait_for_ack(conn_, kRobot, seq, kAckLimit);
    ASSERT_TRUE(ack) << "no ack for seq " << seq << "\n" << rig_.lower()->output();
    EXPECT_EQ(ack->status, "executed") << ack->reason;

    const std::array<double, 4> expected = mode_rpm(mode, speed_mps);
    const double tolerance = tolerance_for(expected);
    const WheelWait wait = wait_for_wheels(conn_, kRobot, expected, tolerance, since, kWheelLimit);
    EXPECT_TRUE(wait.reached) << to_string(mode) << " at " << speed_mps << " m/s: expected "
                              << expected[0] << ", " << expected[1] << ", " << expected[2] << ", "
                              << expected[3] << " rpm; last feedback " << wait.describe();
    EXPECT_EQ(observed_signs(wait.last, tolerance), table1_signs) << wait.describe();
  }

  testing::TestDatabase database_;
  db::Connection conn_ = database_.connect();
  LowerRig rig_{database_.dsn(), kRobot};
};

TEST_F(LowerEndToEnd, ModeCommandsDriveAllFourWheelsWithTable1Signs) {
  rig_.start_simulator();
  rig_.start_lower();

  expect_mode_reached(MovementMode::kLeft, 0.2, kLeftSigns);
  expect_mode_reached(MovementMode::kClockwise, 0.2, kClockwiseSigns);

  const TimePoint since = now();
  const std::int64_t stop = rig_.issue_mode(conn_, "stop", std::nullopt, milliseconds(3000));
  const auto ack = wait_for_ack(conn_, kRobot, stop, kAckLimit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status, "executed") << ack->reason;
  const WheelWait stopped =
      wait_for_wheels(conn_, kRobot, kStopped, kStoppedToleranceRpm, since, kWheelLimit);
  EXPECT_TRUE(stopped.reached) << stopped.describe();

  EXPECT_EQ(rig_.stop_lower(), 0) << rig_.lower()->output();
  EXPECT_NE(rig_.lower()->output().find("executed 3,"), std::string::npos)
      << rig_.lower()->output();
}

TEST_F(LowerEndToEnd, EveryRowOfOneTransactionIsAckedExactlyOnce) {
  rig_.start_simulator();
  rig_.start_lower();

  const TimePoint since = now();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto mode = [](std::string_view name, double speed) {
    return make_mode_command(kRobot, name, speed, milliseconds(3000), now());
  };
  std::vector<Command> rows{mode("forward", 0.1), mode("sideways", 0.1)};
  // Valid in itself but already over when the robot reads it.
  rows.push_back(
      make_mode_command(kRobot, "left", 0.1, milliseconds(1000), now() - milliseconds(2000)));
  rows.push_back(mode("right", 0.15));
  rows.push_back(mode("forward", 5.0));
  // A twist without wz: a missing component must not be read as zero.
  Command twist = mode("", 0.0);
  twist.kind = "twist";
  twist.speed_mps.reset();
  twist.twist = {0.1, 0.0, nan};
  rows.push_back(twist);
  Command jump = mode("", 0.0);
  jump.kind = "jump";
  jump.speed_mps.reset();
  rows.push_back(jump);
  // All signed, in one transaction: newest first, the right turn (seq 4) is the newest valid
  // row; everything older is superseded by it whatever it is, everything newer rejected.
  ASSERT_EQ(rig_.issuer().issue_all(conn_, rows), 1);

  struct Expected {
    std::int64_t seq;
    const char* status;
    const char* reason_part;
  };
  const std::vector<Expected> expected{
      {1, "superseded", "seq 4"}, {2, "superseded", "seq 4"},
      {3, "superseded", "seq 4"}, {4, "executed", ""},
      {5, "rejected", "exceeds"}, {6, "rejected", "not a finite number"},
      {7, "rejected", "jump"},
  };
  ASSERT_TRUE(wait_for_ack(conn_, kRobot, 7, kAckLimit)) << rig_.lower()->output();
  for (const Expected& e : expected) {
    const auto ack = ack_of(conn_, kRobot, e.seq);
    ASSERT_TRUE(ack) << "seq " << e.seq << " has no ack";
    EXPECT_EQ(ack->status, e.status) << "seq " << e.seq << ": " << ack->reason;
    EXPECT_NE(ack->reason.find(e.reason_part), std::string::npos)
        << "seq " << e.seq << " reason: " << ack->reason;
  }
  EXPECT_EQ(count_rows(conn_, "command_acks"), count_rows(conn_, "commands"));

  // The newest valid row is the one that drives.
  const std::array<double, 4> right = mode_rpm(MovementMode::kRight, 0.15);
  const WheelWait wait =
      wait_for_wheels(conn_, kRobot, right, tolerance_for(right), since, kWheelLimit);
  EXPECT_TRUE(wait.reached) << wait.describe();

  EXPECT_EQ(rig_.stop_lower(), 0);
  const std::string out = rig_.lower()->output();
  EXPECT_NE(out.find("executed 1, rejected 3, superseded 3, expired 0"), std::string::npos) << out;
}

// Drives forward, lets the simulator break one drive, and checks what the robot made of it.
class DriveFaultEndToEnd : public LowerEndToEnd {
 protected:
  void run_fault_scenario(const std::vector<std::string>& simulator_fault, int faulty_wheel,
                          std::optional<int> expected_fault_code, const std::string& cause) {
    rig_.start_simulator(simulator_fault);
    rig_.start_lower();

    const TimePoint since = now();
    // A long lease, so a stop before it ends comes from the fault, not from the lease.
    const std::int64_t seq = rig_.issue_mode(conn_, "forward", 0.2, milliseconds(9500));
    const auto ack = wait_for_ack(conn_, kRobot, seq, kAckLimit);
    ASSERT_TRUE(ack) << rig_.lower()->output();
    ASSERT_EQ(ack->status, "executed") << ack->reason;
    const std::array<double, 4> forward = mode_rpm(MovementMode::kForward, 0.2);
    const WheelWait moving =
        wait_for_wheels(conn_, kRobot, forward, tolerance_for(forward), since, kWheelLimit);
    ASSERT_TRUE(moving.reached) << "wheels never reached speed before the fault: "
                                << moving.describe();
    EXPECT_EQ(observed_signs(moving.last, 1.0), kForwardSigns);

    const auto fault =
        wait_for_value([&] { return first_fault_row(conn_); }, kFaultLimit, milliseconds(50));
    ASSERT_TRUE(fault) << "no fault in motor_feedback\n" << rig_.lower()->output();
    EXPECT_EQ(fault->wheel, faulty_wheel);
    EXPECT_FALSE(fault->fault_text.empty());
    if (expected_fault_code) {
      EXPECT_EQ(fault->fault_code, *expected_fault_code);
    }
    EXPECT_NE(fault->fault_code, 0);

    std::vector<int> observable{1, 2, 3, 4};
    // A silent drive sends no feedback at all, so only the others can be seen to stop.
    if (!expected_fault_code) std::erase(observable, faulty_wheel);
    const TimePoint after_fault{std::chrono::microseconds(fault->time_us)};
    const WheelWait stopped = wait_for_wheels(conn_, kRobot, kStopped, kStoppedToleranceRpm,
                                              after_fault, kWheelLimit, observable);
    EXPECT_TRUE(stopped.reached) << stopped.describe();
    for (int wheel : observable) {
      const auto& f = stopped.last[static_cast<std::size_t>(wheel - 1)];
      ASSERT_TRUE(f);
      EXPECT_LT(f->time.time_since_epoch().count(), expires_at_us(conn_, seq))
          << "wheel " << wheel << " stopped only when the lease ended";
    }

    const std::int64_t next = rig_.issue_mode(conn_, "forward", 0.2, milliseconds(3000));
    const auto later = wait_for_ack(conn_, kRobot, next, kAckLimit);
    ASSERT_TRUE(later);
    std::cout << "[ fault    ] wheel " << fault->wheel << " code 0x" << std::hex
              << fault->fault_code << std::dec << " \"" << fault->fault_text << "\"; next command "
              << later->status << ": " << later->reason << std::endl;
    EXPECT_EQ(later->status, "rejected");
    EXPECT_NE(later->reason.find("drive " + std::to_string(faulty_wheel)), std::string::npos)
        << later->reason;
    EXPECT_NE(later->reason.find(cause), std::string::npos) << later->reason;
    EXPECT_NE(fault->fault_text.find(cause), std::string::npos) << fault->fault_text;
    // The robot's history says why it stopped.
    db::Result events = conn_.exec(
        "SELECT detail FROM robot_events WHERE robot_id = $1 AND event = 'drive_fault' "
        "ORDER BY \"time\" LIMIT 1",
        db::Params().add(kRobot));
    ASSERT_EQ(events.rows(), 1);
    EXPECT_NE(std::string(events.text(0, 0)).find(cause), std::string::npos) << events.text(0, 0);
  }
};

TEST_F(DriveFaultEndToEnd, EmcyOnOneDriveStopsAllWheelsAndRejectsLaterCommands) {
  run_fault_scenario({"--fault-emcy", "2:0x2310@4"}, 2, 0x2310, "0x2310");
}

TEST_F(DriveFaultEndToEnd, SilentDriveHeartbeatTimeoutStopsTheOthersAndRejects) {
  run_fault_scenario({"--silent", "3@4"}, 3, std::nullopt, "heartbeat");
}

std::int64_t issue_fault_reset(db::Connection& conn, const LowerRig& rig) {
  Command reset = make_mode_command(kRobot, "", std::nullopt, milliseconds(3000), now());
  reset.kind = std::string(kCommandKindFaultReset);
  return rig.issuer().issue(conn, reset);
}

TEST_F(LowerEndToEnd, UnpluggedAdapterStopsTheRobotAndAFaultResetReconnectsIt) {
  rig_.start_simulator();
  rig_.start_lower();
  const std::int64_t first_seq = rig_.issue_mode(conn_, "forward", 0.2, milliseconds(9500));
  const auto first = wait_for_ack(conn_, kRobot, first_seq, kAckLimit);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, "executed") << first->reason;

  // The USB-CAN adapter goes away: its serial line ends.
  rig_.simulator()->terminate();
  ASSERT_TRUE(rig_.lower()->wait_for_output("stopping all drives", kAckLimit))
      << rig_.lower()->output();

  // relay-lower answering a command issued after the loss shows it went on without the bus
  // (and did not exit when its transport failed).
  auto ack = wait_for_ack(conn_, kRobot, rig_.issue_mode(conn_, "forward", 0.2, milliseconds(3000)),
                          kAckLimit);
  ASSERT_TRUE(ack) << rig_.lower()->output();
  ASSERT_TRUE(rig_.lower()->running()) << rig_.lower()->output();
  EXPECT_EQ(ack->status, "rejected");
  EXPECT_NE(ack->reason.find("transport"), std::string::npos) << ack->reason;

  // A reset while the adapter is still missing says why it failed.
  ack = wait_for_ack(conn_, kRobot, issue_fault_reset(conn_, rig_), kAckLimit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status, "rejected");
  EXPECT_NE(ack->reason.find("cannot reopen"), std::string::npos) << ack->reason;

  // Plugged in again: the next reset reopens it and brings the drives up from the start.
  rig_.start_simulator();
  ack = wait_for_ack(conn_, kRobot, issue_fault_reset(conn_, rig_), kAckLimit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status, "executed") << ack->reason << "\n" << rig_.lower()->output();
  const TimePoint since = now();
  ack = wait_for_ack(conn_, kRobot, rig_.issue_mode(conn_, "forward", 0.2, milliseconds(3000)),
                     kAckLimit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status, "executed") << ack->reason;
  const std::array<double, 4> forward = mode_rpm(MovementMode::kForward, 0.2);
  EXPECT_TRUE(
      wait_for_wheels(conn_, kRobot, forward, tolerance_for(forward), since, kWheelLimit).reached);
  EXPECT_EQ(rig_.stop_lower(), 0) << rig_.lower()->output();
}

TEST_F(LowerEndToEnd, ADatabaseOlderThanRelayLowerIsExitOneSayingMigrate) {
  // As after installing a new relay-lower without migrating: a table it writes is missing.
  conn_.exec("DROP TABLE robot_events");
  rig_.start_simulator();
  ChildProcess lower({RELAY_LOWER_BINARY, "--config", rig_.config_path().string(), "--can",
                      "slcan:" + rig_.slcan_path().string(), "--db", database_.dsn(), "--robot-id",
                      std::to_string(kRobot), "--log-level", "off"},
                     rig_.dir() / "relay-lower-old-schema.log");
  const auto code = lower.wait(milliseconds(20000));
  std::string out = lower.output();
  ASSERT_TRUE(code) << "relay-lower kept running:\n" << out;
  EXPECT_EQ(*code, 1) << out;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_EQ(out.find('\n'), std::string::npos) << "more than one line:\n" << out;
  EXPECT_EQ(out.rfind("relay-lower: error: ", 0), 0u) << out;
  EXPECT_NE(out.find("robot_events"), std::string::npos) << out;
  EXPECT_NE(out.find("run relay-db migrate"), std::string::npos) << out;
}

TEST_F(LowerEndToEnd, RestartDoesNotReplayAckedCommandsAndRunsNewOnes) {
  rig_.start_simulator();
  rig_.start_lower();
  // Still within its lease when relay-lower comes back, so a replay would move the wheels.
  const std::int64_t first_seq = rig_.issue_mode(conn_, "forward", 0.2, milliseconds(9000));
  const auto first = wait_for_ack(conn_, kRobot, first_seq, kAckLimit);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, "executed") << first->reason;
  const std::array<double, 4> forward = mode_rpm(MovementMode::kForward, 0.2);
  ASSERT_TRUE(
      wait_for_wheels(conn_, kRobot, forward, tolerance_for(forward), now(), kWheelLimit).reached);
  // Odometry from the drives' own velocity reports: straight ahead, at the commanded speed.
  db::Result pose;
  wait_for(
      [&] {
        pose = conn_.exec(
            "SELECT x_m, y_m, theta_rad, vx_mps FROM odometry WHERE robot_id = $1 "
            "ORDER BY \"time\" DESC LIMIT 1",
            db::Params().add(kRobot));
        return pose.rows() == 1 && pose.float64(0, 0) >= 0.05;
      },
      kWheelLimit, milliseconds(50));
  ASSERT_EQ(pose.rows(), 1);
  EXPECT_GE(pose.float64(0, 0), 0.05);
  EXPECT_LT(std::abs(pose.float64(0, 1)), 0.01 * pose.float64(0, 0) + 1e-3);
  EXPECT_LT(std::abs(pose.float64(0, 2)), 0.01);
  EXPECT_NEAR(pose.float64(0, 3), 0.2, 0.01);

  ASSERT_EQ(rig_.stop_lower(), 0) << rig_.lower()->output();
  EXPECT_NE(rig_.lower()->output().find("executed 1,"), std::string::npos);

  const TimePoint restarted = now();
  rig_.start_lower();
  EXPECT_NE(rig_.lower()->output().find("last handled seq 1"), std::string::npos)
      << rig_.lower()->output();
  // A replay would be read by the first poll after the restart at the latest. A later row the
  // robot must reject (too fast) shows that poll has happened, without giving the wheels
  // anything to do nor superseding a replayed row: its ack is the event waited for.
  const std::int64_t probe = rig_.issue_mode(conn_, "forward", 5.0, milliseconds(3000));
  const auto probe_ack = wait_for_ack(conn_, kRobot, probe, kAckLimit);
  ASSERT_TRUE(probe_ack) << rig_.lower()->output();
  EXPECT_EQ(probe_ack->status, "rejected") << probe_ack->reason;
  EXPECT_NE(probe_ack->reason.find("exceeds"), std::string::npos) << probe_ack->reason;
  // Then two more feedback periods of all four wheels: long enough for the drives to report a
  // replayed target's ramp, if there were one.
  const TimePoint probe_acked = now();
  auto feedback_since = [&](TimePoint t) {
    return conn_.exec(
        "SELECT count(*), coalesce(max(abs(velocity_rpm)), 0) FROM motor_feedback "
        "WHERE robot_id = $1 AND fault_code IS NULL AND \"time\" >= to_timestamp($2 / 1e6)",
        db::Params().add(kRobot).add(t.time_since_epoch().count()));
  };
  EXPECT_TRUE(wait_for([&] { return feedback_since(probe_acked).int64(0, 0) >= 8; }, kWheelLimit))
      << "no feedback after the restart";
  const db::Result since_restart = feedback_since(restarted);
  EXPECT_GE(since_restart.int64(0, 0), 4) << "no feedback after the restart";
  EXPECT_LE(since_restart.float64(0, 1), kStoppedToleranceRpm)
      << "a wheel turned after the restart although no new command was given (a replay, or "
         "the first run's zero velocities did not reach the drives on SIGTERM)";
  // The bus saw no nonzero target since the restart either.
  EXPECT_EQ(count_nonzero_targets(rig_.target_frames(), restarted.time_since_epoch().count(),
                                  std::numeric_limits<std::int64_t>::max()),
            0);
  // The first run's command still has its one ack; the probe has its own.
  EXPECT_EQ(count_rows(conn_, "command_acks"), 2);
  EXPECT_EQ(ack_of(conn_, kRobot, first_seq)->status, "executed");

  expect_mode_reached(MovementMode::kLeft, 0.2, kLeftSigns);
  EXPECT_EQ(rig_.stop_lower(), 0);
  const std::string out = rig_.lower()->output();
  // The second run executed the left turn only: no replay, and the probe rejected.
  EXPECT_NE(out.find("executed 1, rejected 1, superseded 0, expired 0"), std::string::npos) << out;
}

bool kernel_has_socketcan() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

TEST(LowerCommandLine, SocketCanOnAKernelWithoutItExitsOneWithOneLine) {
  if (kernel_has_socketcan()) GTEST_SKIP() << "this kernel has SocketCAN; see tests/vm";
  // The bus is opened before the database is touched, so no database is needed (and this
  // loopback port is never connected to). A trusted key, so the configuration is complete.
  const auto keys = std::filesystem::temp_directory_path() /
                    ("relay_e2e_lower_socketcan_keys_" + std::to_string(::getpid()));
  std::filesystem::create_directories(keys);
  signing::write_key_pair(signing::generate_key_pair("host"), keys);
  ChildProcess lower(
      {RELAY_LOWER_BINARY, "--trusted-key", (keys / "host.pub").string(), "--can", "socketcan:can0",
       "--db", "host=127.0.0.1 port=1 dbname=unused connect_timeout=1"},
      std::filesystem::temp_directory_path() /
          ("relay_e2e_lower_socketcan_" + std::to_string(::getpid()) + ".log"));
  const auto code = lower.wait(milliseconds(10000));
  std::string out = lower.output();
  std::filesystem::remove(lower.log_file());
  std::filesystem::remove_all(keys);
  ASSERT_TRUE(code) << "relay-lower kept running";
  EXPECT_EQ(*code, 1) << out;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_EQ(out.find('\n'), std::string::npos) << "more than one line:\n" << out;
  EXPECT_EQ(out.rfind("relay-lower: error: ", 0), 0u) << out;
  EXPECT_NE(out.find("no SocketCAN support"), std::string::npos) << out;
  EXPECT_NE(out.find("SLCAN"), std::string::npos) << out;
  EXPECT_NE(out.find("--can slcan:"), std::string::npos) << out;
}

TEST(LowerCommandLine, BadFlagsExitTwoWithOneLine) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::vector<std::vector<std::string>> cases{
      {"--no-such-flag"},    {"--can", "carrier-pigeon:0"}, {"--poll-ms", "0"},
      {"--robot-id", "one"}, {"--log-level", "loud"},
  };
  int index = 0;
  for (const auto& flags : cases) {
    std::vector<std::string> argv{RELAY_LOWER_BINARY};
    argv.insert(argv.end(), flags.begin(), flags.end());
    ChildProcess lower(argv, dir / ("relay_e2e_lower_flags_" + std::to_string(::getpid()) + "_" +
                                    std::to_string(index++) + ".log"));
    const auto code = lower.wait(milliseconds(10000));
    std::string out = lower.output();
    std::filesystem::remove(lower.log_file());
    ASSERT_TRUE(code) << lower.command_line();
    EXPECT_EQ(*code, 2) << lower.command_line() << "\n" << out;
    while (!out.empty() && out.back() == '\n') out.pop_back();
    EXPECT_EQ(out.rfind("relay-lower: error: ", 0), 0u) << out;
    EXPECT_EQ(out.find('\n'), std::string::npos) << lower.command_line() << "\n" << out;
  }
}

TEST_F(LowerEndToEnd, CommitToCanLatencyWithAndWithoutNotify) {
  rig_.start_simulator();
  CommandLatencyOptions options;
  options.robot_id = kRobot;
  options.issuer = &rig_.issuer();
  options.count = 50;
  options.period = milliseconds(150);
  for (const bool notify : {true, false}) {
    rig_.start_lower(notify ? std::vector<std::string>{} : std::vector<std::string>{"--no-notify"});
    const std::vector<CommandLatencySample> samples = measure_command_latency(conn_, options);
    ASSERT_EQ(samples.size(), static_cast<std::size_t>(options.count));
    for (const CommandLatencySample& s : samples) {
      EXPECT_EQ(s.status, "executed") << "seq " << s.seq;
      EXPECT_TRUE(s.commit_to_executed_ms) << "seq " << s.seq;
    }
    std::cout << "[ latency  ] " << (notify ? "NOTIFY    " : "--no-notify") << " "
              << summarize_latency(samples) << std::endl;
    EXPECT_EQ(rig_.stop_lower(), 0);
  }
}

std::vector<std::vector<std::string>> csv_rows(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::size_t start = 0;
    for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos;
         start = comma + 1) {
      fields.push_back(line.substr(start, comma - start));
    }
    fields.push_back(line.substr(start));
    rows.push_back(std::move(fields));
  }
  return rows;
}

// The benchmark's robots read as their own logins (relay_robot_<id>_login, as deploy/pg-local
// logins names them): provisioned in this test's database. Logins are cluster-wide, so only the
// ones this test created are dropped again.
class BenchRobotLogins {
 public:
  BenchRobotLogins(db::Connection& owner, std::vector<std::int32_t> robots) : owner_(owner) {
    for (const std::int32_t id : robots) {
      const std::string login = "relay_robot_" + std::to_string(id) + "_login";
      if (owner_.exec("SELECT 1 FROM pg_roles WHERE rolname = $1", db::Params().add(login))
              .rows() == 0) {
        created_.push_back(login);
      }
      owner_.exec("SELECT relay_provision_login($1, 'robot', $2)", db::Params().add(login).add(id));
    }
  }
  ~BenchRobotLogins() {
    for (const std::string& login : created_) {
      try {
        owner_.exec("DROP OWNED BY " + login);
        owner_.exec("DROP ROLE " + login);
      } catch (const db::DbError&) {
        // Still connected somewhere: left for the next run to reuse.
      }
    }
  }
  BenchRobotLogins(const BenchRobotLogins&) = delete;
  BenchRobotLogins& operator=(const BenchRobotLogins&) = delete;

 private:
  db::Connection& owner_;
  std::vector<std::string> created_;
};

TEST(RelayDbBenchLatency, MeasuresEveryCommandInEveryModeAndWritesCsvAndPng) {
  testing::TestDatabase database;
  db::Connection owner = database.connect();
  const BenchRobotLogins logins(owner, {9000, 9001, 9002});
  const auto out =
      std::filesystem::temp_directory_path() / ("relay_bench_latency_" + testing::unique_suffix());
  const std::string flags = " --db '" + database.dsn() + "' --out '" + out.string() +
                            "' --lower-bin " + RELAY_LOWER_BINARY + " --sim-drive-bin " +
                            RELAY_SIM_DRIVE_BINARY;
  const auto r =
      testing::run_process(std::string(RELAY_DB_BINARY) + " bench latency --count 20" + flags);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("notify, frame leaving relay-lower: p50 "), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("x the bare round's p50"), std::string::npos) << r.output;

  // Header, then per robot mode the frame sent and the frame at the adapter, then bare.
  const auto summary = csv_rows(out / "summary.csv");
  ASSERT_EQ(summary.size(), 6u);
  const std::vector<std::pair<std::string, std::string>> rows = {{"notify", "frame sent"},
                                                                 {"notify", "frame at adapter"},
                                                                 {"poll", "frame sent"},
                                                                 {"poll", "frame at adapter"},
                                                                 {"bare", "row fetched"}};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(summary[i + 1][0], rows[i].first);
    EXPECT_EQ(summary[i + 1][1], rows[i].second);
    EXPECT_EQ(summary[i + 1][2], "20");
  }
  const auto samples = csv_rows(out / "samples.csv");
  ASSERT_EQ(samples.size(), 1u + 3u * 20u);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    ASSERT_EQ(samples[i].size(), 7u);
    if (samples[i][0] == "bare") continue;
    // Each robot command was sent by relay-lower and its frame stamped by the adapter. (No
    // order between the two stamps: two processes on two cores take them.)
    EXPECT_FALSE(samples[i][3].empty()) << "sample " << i;
    EXPECT_FALSE(samples[i][5].empty()) << "sample " << i;
  }
  // Each mode's histogram shows its own samples (the frame at the adapter; bare: the row
  // fetched), as samples.csv lists them, with their p50 and p99 marked.
  for (const char* mode : {"notify", "poll", "bare"}) {
    std::vector<double> arrived_ms;
    for (std::size_t i = 1; i < samples.size(); ++i) {
      if (samples[i][0] == mode) arrived_ms.push_back(std::stod(samples[i][6]));
    }
    ASSERT_EQ(arrived_ms.size(), 20u) << mode;
    const auto png = out / ("latency-" + std::string(mode) + ".png");
    const HistogramPicture picture = read_histogram_png(png);
    EXPECT_EQ(histogram_mismatch(picture, arrived_ms), "") << png;
  }
  // The summary chart: p50 and p99 of each row of summary.csv, in its order, on a log axis.
  std::vector<double> summary_bars;
  for (std::size_t i = 1; i < summary.size(); ++i) {
    summary_bars.push_back(std::stod(summary[i][3]));
    summary_bars.push_back(std::stod(summary[i][5]));
  }
  EXPECT_EQ(log_bar_chart_mismatch(read_bar_chart_png(out / "latency.png"), summary_bars), "");
  // The bare rounds took turns on the listeners connected before and after relay-lower.
  EXPECT_NE(r.output.find("on the listener connected before relay-lower"), std::string::npos)
      << r.output;
  // Every robot command was executed once; the bare rounds' robots (one per listener, ten
  // rounds each) have no acks.
  db::Connection conn = database.connect();
  EXPECT_EQ(conn.exec("SELECT count(*) FROM command_acks WHERE robot_id = 9000 AND status = "
                      "'executed'")
                .int64(0, 0),
            40);
  for (const int bare_robot : {9001, 9002}) {
    EXPECT_EQ(
        conn.exec("SELECT count(*) FROM commands WHERE robot_id = $1", db::Params().add(bare_robot))
            .int64(0, 0),
        10)
        << bare_robot;
    EXPECT_EQ(conn.exec("SELECT count(*) FROM command_acks WHERE robot_id = $1",
                        db::Params().add(bare_robot))
                  .int64(0, 0),
              0)
        << bare_robot;
  }
  std::filesystem::remove_all(out);
}

TEST(RelayDbBenchLatency, MissingDaemonBinaryIsExit1WithOneLine) {
  const auto r =
      testing::run_process(std::string(RELAY_DB_BINARY) +
                           " bench latency --count 5 --lower-bin /nonexistent/relay-lower");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/relay-lower"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace relay::e2e

// Issue 10 end to end: the real relay-lower against relay-sim-drive over SLCAN, fed the rows and
// the actions the issue found dangerous. "Nothing moves" is read from the frames the simulated
// drives received (relay-sim-drive --frame-log): no RPDO with a nonzero wheel target. Deadlines
// are safety nets for a loaded machine; the figures printed are the measurements.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <thread>

#include "command_issuer.hpp"
#include "hostile_support.hpp"
#include "lower_rig.hpp"
#include "relay/db/transaction.hpp"
#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/time_text.hpp"
#include "test_database.hpp"
#include "wait_for.hpp"

namespace relay::e2e {
namespace {

using std::chrono::milliseconds;

constexpr std::int64_t kForever = std::numeric_limits<std::int64_t>::max();

std::string reason_of(db::Connection& conn, std::int64_t seq) {
  const auto ack = ack_of(conn, kRobot, seq);
  return ack ? ack->status + ": " + ack->reason : "(no ack)";
}

// When each of the four drives had received a zero target at or after `since_us`: the latest of
// the four first such frames, or nothing while one is missing.
std::optional<std::int64_t> all_zero_after(const std::vector<TargetFrame>& frames,
                                           std::int64_t since_us) {
  std::array<std::optional<std::int64_t>, 4> first;
  for (const TargetFrame& f : frames) {
    if (f.host_time_us < since_us || f.target != 0 || f.node < 1 || f.node > 4) continue;
    auto& slot = first[static_cast<std::size_t>(f.node - 1)];
    if (!slot) slot = f.host_time_us;
  }
  std::int64_t latest = 0;
  for (const auto& t : first) {
    if (!t) return std::nullopt;
    latest = std::max(latest, *t);
  }
  return latest;
}

class SafetyEndToEnd : public ::testing::Test {
 protected:
  std::int64_t nonzero_frames_since(std::int64_t from_us) {
    return count_nonzero_targets(rig_.target_frames(), from_us, kForever);
  }
  // The wheels are at rest now (every wheel's latest feedback within 1 rpm of zero).
  void expect_at_rest(TimePoint since) {
    const WheelWait rest = wait_for_wheels(owner_, kRobot, kStopped, 1.0, since, kWheelLimit);
    EXPECT_TRUE(rest.reached) << rest.describe();
  }
  void expect_valid_command_executes() {
    const TimePoint since = now();
    const std::int64_t from = wall_us();
    const std::int64_t seq = rig_.issue_mode(owner_, "forward", 0.1, milliseconds(3000));
    const auto ack = wait_for_ack(owner_, kRobot, seq, kAckLimit);
    ASSERT_TRUE(ack) << rig_.lower()->output();
    EXPECT_EQ(ack->status, "executed") << ack->reason;
    const auto rpm = mecanum::MecanumKinematics{}
                         .motor_rpm_for_mode(MovementMode::kForward, 0.1)
                         ->speeds.motor_rpm;
    EXPECT_TRUE(wait_for_wheels(owner_, kRobot, rpm, 2.0, since, kWheelLimit).reached);
    // Its targets are in the frame log: the log sees what "nothing moves" is read from.
    EXPECT_GE(nonzero_frames_since(from), 4);
  }
  std::int64_t event_count(const std::string& event) {
    return owner_
        .exec("SELECT count(*) FROM robot_events WHERE robot_id = $1 AND event = $2",
              db::Params().add(kRobot).add(event))
        .int64(0, 0);
  }

  testing::TestDatabase database_;
  db::Connection owner_ = database_.connect();
  LowerRig rig_{database_.dsn(), kRobot};
};

// Defect 1: the lifetime of '4713-01-01 BC' .. '294000-01-01' overflowed to a negative number
// and the lease deadline overflowed again: the robot drove until another command came.
TEST_F(SafetyEndToEnd, TheLeaseBypassRowIsRejectedAndNoNonzeroTargetReachesTheBus) {
  drop_command_checks(owner_);
  rig_.start_simulator();
  rig_.start_lower();
  const std::int64_t from = wall_us();
  const TimePoint since = now();
  const std::string bc = "4713-01-01 00:00+00 BC";
  const std::string far = "294000-01-01 00:00+00";
  // The row of the issue (unsigned) ...
  RawCommandRow bypass;
  bypass.issued_at = bc;
  bypass.expires_at = far;
  bypass.mode = "forward";
  bypass.speed_mps = "0.2";
  const std::int64_t unsigned_seq = insert_raw(owner_, bypass);
  // ... and the same times under a valid signature: the times alone must stop it.
  db::Result epochs = owner_.exec(
      "SELECT trunc(extract(epoch FROM $1::timestamptz) * 1000000)::bigint, "
      "trunc(extract(epoch FROM $2::timestamptz) * 1000000)::bigint",
      db::Params().add(bc).add(far));
  Command c = make_mode_command(kRobot, "forward", 0.2, milliseconds(0),
                                TimePoint(std::chrono::microseconds(epochs.int64(0, 0))));
  c.expires_at = TimePoint(std::chrono::microseconds(epochs.int64(0, 1)));
  c.seq = reserve_seqs(owner_, kRobot, 1);
  RawCommandRow signed_bypass = raw_row_of(signed_with(rig_.key_pair(), c));
  signed_bypass.seq = c.seq;
  signed_bypass.issued_at = bc;
  signed_bypass.expires_at = far;
  insert_raw(owner_, signed_bypass);

  ASSERT_TRUE(wait_until_acked(owner_, kRobot, {unsigned_seq, c.seq}, kAckLimit))
      << rig_.lower()->output();
  for (const std::int64_t seq : {unsigned_seq, c.seq}) {
    EXPECT_EQ(ack_of(owner_, kRobot, seq)->status, "rejected") << reason_of(owner_, seq);
    EXPECT_NE(reason_of(owner_, seq).find("not representable"), std::string::npos)
        << reason_of(owner_, seq);
  }
  expect_at_rest(since);
  EXPECT_EQ(nonzero_frames_since(from), 0);
  EXPECT_EQ(event_count("lease_expired"), 0);  // nothing ran, so no lease ran out either
  expect_valid_command_executes();
}

// Defect 2: infinite times, an epoch beyond bigint, NaN speeds and oversized text made every
// fetch fail ("cannot convert infinity to bigint"): nothing after them was ever read.
TEST_F(SafetyEndToEnd, PoisonRowsAreEachRejectedAndTheCommandAfterThemExecutes) {
  drop_command_checks(owner_);
  rig_.start_simulator();
  rig_.start_lower();
  const std::int64_t from = wall_us();
  std::vector<std::pair<RawCommandRow, std::string>> poison;
  // Times valid in themselves, so each row's reason is about its poison.
  auto fresh = [] {
    RawCommandRow r;
    r.issued_at = to_timestamptz(now());
    r.expires_at = to_timestamptz(now() + milliseconds(3000));
    r.mode = "forward";
    r.speed_mps = "0.2";
    return r;
  };
  {
    RawCommandRow r = fresh();
    r.expires_at = "infinity";
    poison.emplace_back(r, "expires_at is not a representable time");
  }
  {
    RawCommandRow r = fresh();
    r.issued_at = "-infinity";
    poison.emplace_back(r, "issued_at is not a representable time");
  }
  {
    RawCommandRow r = fresh();
    r.expires_at = "294276-12-31 00:00+00";  // past int64 microseconds, within timestamptz
    poison.emplace_back(r, "expires_at is not a representable time");
  }
  for (const auto& [speed, reason] : std::vector<std::pair<const char*, const char*>>{
           {"NaN", "speed_mps nan is not a finite"},
           {"Infinity", "speed_mps inf is not a finite"}}) {
    RawCommandRow r = fresh();
    r.speed_mps = speed;
    poison.emplace_back(r, reason);
  }
  {
    RawCommandRow r = fresh();
    r.rule = std::string(10000, 'x');
    poison.emplace_back(r, "rule is longer than 200 bytes");
  }
  std::vector<std::int64_t> seqs;
  for (const auto& [row, reason] : poison) seqs.push_back(insert_raw(owner_, row));
  ASSERT_TRUE(wait_until_acked(owner_, kRobot, seqs, kAckLimit)) << rig_.lower()->output();
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    EXPECT_EQ(ack_of(owner_, kRobot, seqs[i])->status, "rejected") << reason_of(owner_, seqs[i]);
    EXPECT_NE(reason_of(owner_, seqs[i]).find(poison[i].second), std::string::npos)
        << reason_of(owner_, seqs[i]);
  }
  EXPECT_EQ(nonzero_frames_since(from), 0);
  EXPECT_EQ(event_count("database_lost"), 0);  // the fetch never failed
  expect_valid_command_executes();
  EXPECT_EQ(rig_.lower()->output().find("poll:"), std::string::npos) << rig_.lower()->output();
}

// Defect 3: with two writers, a seq committed after a higher one was never fetched nor acked.
// Seqs are reserved under a per-robot lock held until commit, so commit order follows seq order.
TEST_F(SafetyEndToEnd, TwoConcurrentWritersCommitInSeqOrderAndEveryRowIsAckedOnce) {
  rig_.start_simulator();
  rig_.start_lower();
  const std::string writer = "writer_" + testing::unique_suffix();
  owner_.exec("SELECT relay_provision_login($1, 'host')", db::Params().add(writer));
  {
    db::Connection a(database_.dsn() + " user=" + writer);
    db::Connection b(database_.dsn() + " user=" + writer);
    // Writers issue commands; they can no longer insert them.
    try {
      a.exec(
          "INSERT INTO commands (robot_id, seq, expires_at, kind) "
          "VALUES (1, 1000, clock_timestamp() + interval '1 s', 'mode')");
      ADD_FAILURE() << "a writer inserted into commands";
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), "42501") << e.what();
    }
    const std::int64_t a_pid = a.exec("SELECT pg_backend_pid()").int64(0, 0);
    auto stop = [&] { return make_mode_command(kRobot, "stop", 0.0, milliseconds(3000), now()); };

    b.exec("BEGIN");
    Command cb = stop();
    cb.seq = reserve_seqs(b, kRobot, 1);
    issue_stored(b, rig_.issuer().signed_form(cb));
    // A reserves while B is open: it waits for B's lock on the robot's sequence row.
    std::atomic<std::int64_t> a_seq{0};
    std::thread ta([&] {
      db::Transaction tx(a);
      Command ca = stop();
      ca.seq = reserve_seqs(a, kRobot, 1);
      issue_stored(a, rig_.issuer().signed_form(ca));
      tx.commit();
      a_seq = ca.seq;
    });
    const bool waiting = wait_for(
        [&] {
          return owner_
                     .exec(
                         "SELECT coalesce(wait_event_type, '') = 'Lock' FROM pg_stat_activity "
                         "WHERE pid = $1",
                         db::Params().add(a_pid))
                     .text(0, 0) == "t";
        },
        milliseconds(10000), milliseconds(5));
    EXPECT_TRUE(waiting) << "A's reservation did not wait for B";
    EXPECT_EQ(a_seq.load(), 0);
    b.exec("COMMIT");
    ta.join();
    ASSERT_EQ(a_seq.load(), cb.seq + 1);

    ASSERT_TRUE(wait_until_acked(owner_, kRobot, {cb.seq, a_seq.load()}, kAckLimit));
    const AckTally t = tally_acks(owner_, kRobot, {cb.seq, a_seq.load()});
    EXPECT_EQ(t.without_exactly_one_ack, 0);
    // B's row was committed first, so it cannot be acked after A's.
    EXPECT_EQ(
        owner_
            .exec("SELECT (SELECT stored_at FROM command_acks WHERE robot_id = 1 AND seq = $1) "
                  "<= (SELECT stored_at FROM command_acks WHERE robot_id = 1 AND seq = $2)",
                  db::Params().add(cb.seq).add(a_seq.load()))
            .text(0, 0),
        "t");
  }

  // A row the owner inserts late, below seqs already handled (a gap left by a reservation that
  // was not used, filled with the seq trigger off): the sweep acks it superseded, it never runs.
  std::int64_t gap = 0;
  {
    db::Transaction tx(owner_);
    gap = reserve_seqs(owner_, kRobot, 2);
    Command next = make_mode_command(kRobot, "stop", 0.0, milliseconds(3000), now());
    next.seq = gap + 1;
    issue_stored(owner_, rig_.issuer().signed_form(next));
    tx.commit();
  }
  ASSERT_TRUE(wait_for_ack(owner_, kRobot, gap + 1, kAckLimit));
  const std::int64_t from = wall_us();
  owner_.exec("ALTER TABLE commands DISABLE TRIGGER commands_seq_increasing");
  Command late = make_mode_command(kRobot, "forward", 0.2, milliseconds(9000), now());
  late.seq = gap;
  RawCommandRow late_row = raw_row_of(rig_.issuer().signed_form(late));
  late_row.seq = gap;
  insert_raw(owner_, late_row);
  owner_.exec("ALTER TABLE commands ENABLE TRIGGER commands_seq_increasing");
  // The sweep runs every few seconds.
  const auto ack = wait_for_ack(owner_, kRobot, gap, milliseconds(15000));
  ASSERT_TRUE(ack) << rig_.lower()->output();
  EXPECT_EQ(ack->status, "superseded");
  EXPECT_EQ(ack->reason, "committed after seq " + std::to_string(gap + 1) + " had been handled");
  EXPECT_EQ(nonzero_frames_since(from), 0);
  db::Result all = owner_.exec("SELECT seq FROM commands WHERE robot_id = 1");
  std::vector<std::int64_t> seqs;
  for (int i = 0; i < all.rows(); ++i) seqs.push_back(all.int64(i, 0));
  EXPECT_EQ(tally_acks(owner_, kRobot, seqs).without_exactly_one_ack, 0);
  rig_.stop_lower();
  owner_.exec("DROP OWNED BY " + writer);
  owner_.exec("DROP ROLE " + writer);
}

// Defect 5: 2,000 pending rows delayed a stop by 3 s (read oldest first, 64 per poll) so that it
// expired unexecuted. Target: with 10,000 pending rows the stop reaches the bus within 150 ms
// and all 10,000 have one ack within 2 s. Asserted with generous bounds; printed as measured.
TEST_F(SafetyEndToEnd, AStopBehindTenThousandPendingRowsReachesTheBusAtOnce) {
  // Leases long enough that the backlog is still valid when it is committed (signing and
  // storing ten thousand rows takes seconds here).
  rig_.set_config(std::string(R"({"limits": {"max_lifetime_ms": 60000}, "signing": {)") +
                  R"("trusted_keys": ["keys/)" + LowerRig::kKeyId + R"(.pub"]}})");
  rig_.start_simulator();
  rig_.start_lower();
  constexpr int kBacklog = 10000;
  std::vector<Command> forward;
  forward.reserve(kBacklog);
  for (int i = 0; i < kBacklog; ++i) {
    forward.push_back(make_mode_command(kRobot, "forward", 0.2, milliseconds(40000), now()));
  }
  const auto issuing = std::chrono::steady_clock::now();
  const std::int64_t first = rig_.issuer().issue_all(owner_, std::move(forward));
  std::cout << "[ backlog  ] " << kBacklog << " rows signed and committed in "
            << std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() - issuing)
                   .count()
            << " ms" << std::endl;
  // Read before the stop is issued, not after: the robot may act on the stop's NOTIFY before
  // this thread runs again, and a clock read after the commit then misses the stop's own zero
  // targets and finds the next ones, those of its lease ending 5 s later. The figure is so an
  // upper bound on commit-to-bus, by the commit's round trip.
  const std::int64_t committed_us = wall_us();
  const std::int64_t stop_seq = rig_.issue_mode(owner_, "stop", 0.0, milliseconds(5000));
  ASSERT_EQ(stop_seq, first + kBacklog);

  const std::optional<std::int64_t> on_bus_us =
      wait_for_value([&] { return all_zero_after(rig_.target_frames(), committed_us); },
                     milliseconds(10000), milliseconds(2));
  std::vector<std::int64_t> seqs;
  for (std::int64_t s = first; s <= stop_seq; ++s) seqs.push_back(s);
  const bool all_acked = wait_until_acked(owner_, kRobot, seqs, milliseconds(20000));
  const std::int64_t acked_us = wall_us();
  ASSERT_TRUE(on_bus_us) << "the stop never reached the bus\n" << rig_.lower()->output();
  ASSERT_TRUE(all_acked) << rig_.lower()->output();
  const double stop_ms = static_cast<double>(*on_bus_us - committed_us) / 1000.0;
  const double acks_ms = static_cast<double>(acked_us - committed_us) / 1000.0;
  std::cout << "[ backlog  ] " << kBacklog << " pending signed rows, then a stop: zero targets on "
            << "all four drives " << stop_ms << " ms after its commit (target 150 ms); all "
            << seqs.size() << " rows acked within " << acks_ms << " ms (target 2000 ms)"
            << std::endl;
  EXPECT_LT(stop_ms, 2000.0);
  // And once the stop's zero targets are there, none of the backlog's forwards moves a wheel.
  EXPECT_EQ(count_nonzero_targets(rig_.target_frames(), *on_bus_us, kForever), 0)
      << "a forward of the backlog ran after the stop";
  EXPECT_LT(acks_ms, 10000.0);
  const auto stop_ack = ack_of(owner_, kRobot, stop_seq);
  EXPECT_EQ(stop_ack->status, "executed") << stop_ack->reason;
  const AckTally t = tally_acks(owner_, kRobot, seqs);
  EXPECT_EQ(t.without_exactly_one_ack, 0);
  EXPECT_GE(t.superseded, kBacklog - 1);  // one forward may have run before the stop came
  expect_at_rest(now());
}

// Item 10: the robot obeys only the host's key. Rows a stolen writer login or a tampered
// database could produce: all rejected, nothing moves.
TEST_F(SafetyEndToEnd, RowsNotSignedByTheHostForThisRobotAndSeqAreRejected) {
  rig_.start_simulator();
  rig_.start_lower();
  const std::int64_t from = wall_us();
  const TimePoint since = now();
  const signing::KeyPair impostor = signing::generate_key_pair(LowerRig::kKeyId);
  const signing::KeyPair unknown = signing::generate_key_pair("someone-else");
  auto forward = [] {
    return make_mode_command(kRobot, "forward", 0.3, milliseconds(3000), now());
  };
  std::vector<std::pair<std::int64_t, std::string>> rows;

  // Unsigned, as SQL would insert it.
  RawCommandRow plain = raw_row_of(forward());
  rows.emplace_back(insert_raw(owner_, plain), "unsigned command");
  // Forged: the host's key id, another key.
  {
    Command c = forward();
    c.seq = reserve_seqs(owner_, kRobot, 1);
    RawCommandRow r = raw_row_of(signed_with(impostor, c));
    r.seq = c.seq;
    rows.emplace_back(insert_raw(owner_, r), "bad signature (does not verify");
  }
  // Unknown key.
  {
    Command c = forward();
    c.seq = reserve_seqs(owner_, kRobot, 1);
    RawCommandRow r = raw_row_of(signed_with(unknown, c));
    r.seq = c.seq;
    rows.emplace_back(insert_raw(owner_, r), "unknown key id");
  }
  // A valid signature, then a field changed (in the same transaction, so the robot never sees
  // the original).
  for (const char* change :
       {"UPDATE commands SET speed_mps = 0.5 WHERE robot_id = $1 AND seq = $2",
        "UPDATE commands SET mode = 'backward' WHERE robot_id = $1 AND seq = $2",
        "UPDATE commands SET expires_at = expires_at + interval '1 ms' "
        "WHERE robot_id = $1 AND seq = $2"}) {
    db::Transaction tx(owner_);
    Command c = forward();
    c.seq = reserve_seqs(owner_, kRobot, 1);
    issue_stored(owner_, rig_.issuer().signed_form(c));
    owner_.exec(change, db::Params().add(kRobot).add(c.seq));
    tx.commit();
    rows.emplace_back(c.seq, "bad signature (does not verify");
  }
  // Valid for robot 2, copied to robot 1.
  {
    Command c = forward();
    c.robot_id = 2;
    c.seq = reserve_seqs(owner_, kRobot, 1);  // the slot it is copied into
    RawCommandRow r = raw_row_of(rig_.issuer().signed_form(c));
    r.robot_id = kRobot;
    r.seq = c.seq;
    rows.emplace_back(insert_raw(owner_, r), "bad signature (does not verify");
  }
  // Valid for another seq of robot 1 (a replay of a signed row into a later slot).
  {
    Command c = forward();
    c.seq = reserve_seqs(owner_, kRobot, 1);
    Command other = c;
    other.seq = c.seq + 1000;
    RawCommandRow r = raw_row_of(rig_.issuer().signed_form(other));
    r.seq = c.seq;
    rows.emplace_back(insert_raw(owner_, r), "bad signature (does not verify");
  }
  std::vector<std::int64_t> seqs;
  for (const auto& [seq, reason] : rows) seqs.push_back(seq);
  ASSERT_TRUE(wait_until_acked(owner_, kRobot, seqs, kAckLimit)) << rig_.lower()->output();
  for (const auto& [seq, reason] : rows) {
    EXPECT_EQ(ack_of(owner_, kRobot, seq)->status, "rejected") << reason_of(owner_, seq);
    EXPECT_NE(reason_of(owner_, seq).find(reason), std::string::npos) << reason_of(owner_, seq);
  }
  expect_at_rest(since);
  EXPECT_EQ(nonzero_frames_since(from), 0);
  expect_valid_command_executes();
}

// Defect 6: 97 analyst sessions locked robot and host logins out. Analysts now have a login
// limit of their own; the robot's sessions stay open, and a reconnect still gets a slot.
TEST_F(SafetyEndToEnd, TwoHundredAnalystConnectionsNeverLockTheRobotOut) {
  const std::string robot_login = "robot1_" + testing::unique_suffix();
  const std::string analyst = "analyst_" + testing::unique_suffix();
  owner_.exec("SELECT relay_provision_login($1, 'robot', 1)", db::Params().add(robot_login));
  owner_.exec("SELECT relay_provision_login($1, 'analyst')", db::Params().add(analyst));
  {
    LowerRig rig(database_.dsn() + " user=" + robot_login, kRobot);
    rig.start_simulator();
    rig.start_lower();

    std::vector<db::Connection> held;
    std::atomic<int> refused{0};
    std::thread flood(
        [&] { refused = flood_connections(database_.dsn() + " user=" + analyst, 200, held); });
    struct Joiner {
      std::thread& thread;
      ~Joiner() {
        if (thread.joinable()) thread.join();
      }
    } joiner{flood};
    // Meanwhile the robot keeps executing, and its sessions, cut by the server, come back.
    int executed = 0;
    for (int i = 0; i < 6; ++i) {
      if (i == 3) {
        // The analysts at their limit now: the robot's login still gets its sessions back.
        flood.join();
        owner_.exec("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE usename = $1",
                    db::Params().add(robot_login));
      }
      const std::int64_t seq =
          rig.issue_mode(owner_, i % 2 ? "left" : "right", 0.1, milliseconds(3000));
      const auto ack = wait_for_ack(owner_, kRobot, seq, kAckLimit);
      ASSERT_TRUE(ack) << rig.lower()->output();
      executed += ack->status == "executed";
    }
    const std::int64_t seq = rig.issue_mode(owner_, "stop", 0.0, milliseconds(3000));
    const auto ack = wait_for_ack(owner_, kRobot, seq, kAckLimit);
    ASSERT_TRUE(ack);
    EXPECT_EQ(ack->status, "executed");
    std::cout << "[ analysts ] 200 attempts: " << held.size() << " sessions held, "
              << refused.load() << " refused; robot executed " << executed
              << " of 6 commands during the flood" << std::endl;
    EXPECT_EQ(static_cast<int>(held.size()) + refused.load(), 200);
    EXPECT_LE(held.size(), 10u);
    EXPECT_EQ(executed, 6);
    const std::string out = rig.lower()->output();
    EXPECT_EQ(out.find("too many connections"), std::string::npos) << out;
    EXPECT_EQ(out.find("remaining connection slots"), std::string::npos) << out;
    // Its own login's sessions were cut once, and it came back.
    std::size_t connects = 0;
    for (std::size_t at = out.find("connected to"); at != std::string::npos;
         at = out.find("connected to", at + 1)) {
      ++connects;
    }
    EXPECT_GE(connects, 2u) << out;
    EXPECT_EQ(rig.stop_lower(), 0) << rig.lower()->output();
    held.clear();
  }
  for (const std::string& login : {robot_login, analyst}) {
    owner_.exec("DROP OWNED BY " + login);
    owner_.exec("DROP ROLE " + login);
  }
}

// Item 8: a relay-lower whose --robot-id does not match its login exited 0 after a stream of
// row-level-security errors.
TEST_F(SafetyEndToEnd, ARobotIdThatIsNotTheLoginsRobotIsExitTwoWithOneLine) {
  const std::string login = "robot8_" + testing::unique_suffix();
  owner_.exec("SELECT relay_provision_login($1, 'robot', 8)", db::Params().add(login));
  rig_.start_simulator();
  ChildProcess lower({RELAY_LOWER_BINARY, "--config", rig_.config_path().string(), "--can",
                      "slcan:" + rig_.slcan_path().string(), "--db",
                      database_.dsn() + " user=" + login, "--robot-id", "7", "--log-level", "off"},
                     rig_.dir() / "relay-lower-wrong-robot.log");
  const auto code = lower.wait(milliseconds(20000));
  std::string out = lower.output();
  ASSERT_TRUE(code) << "relay-lower kept running:\n" << out;
  EXPECT_EQ(*code, 2) << out;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_EQ(out.find('\n'), std::string::npos) << "more than one line:\n" << out;
  EXPECT_EQ(
      out.rfind("relay-lower: error: login " + login + " speaks for robot 8, not --robot-id 7", 0),
      0u)
      << out;
  owner_.exec("DROP OWNED BY " + login);
  owner_.exec("DROP ROLE " + login);
}

// Unsigned operation only when asked for, and then said at start.
TEST_F(SafetyEndToEnd, UnsignedRowsRunOnlyWithRequireSignaturesFalseWhichIsWarnedAtStart) {
  rig_.set_config(std::string(R"({"signing": {"require_signatures": false, "trusted_keys": )") +
                  R"(["keys/)" + LowerRig::kKeyId + R"(.pub"]}})");
  rig_.start_simulator();
  rig_.start_lower();
  EXPECT_NE(rig_.lower()->output().find("signatures are not required"), std::string::npos)
      << rig_.lower()->output();
  const CommandIssuer unsigned_issuer;
  const std::int64_t plain =
      unsigned_issuer.issue_mode(owner_, kRobot, "left", 0.1, milliseconds(3000));
  const auto ack = wait_for_ack(owner_, kRobot, plain, kAckLimit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status, "executed") << ack->reason;
  // A signature under a listed key is still verified: changed after signing, rejected.
  Command c = make_mode_command(kRobot, "forward", 0.2, milliseconds(3000), now());
  c.seq = reserve_seqs(owner_, kRobot, 1);
  Command tampered = rig_.issuer().signed_form(c);
  tampered.speed_mps = 0.3;
  RawCommandRow r = raw_row_of(tampered);
  r.seq = c.seq;
  insert_raw(owner_, r);
  const auto bad = wait_for_ack(owner_, kRobot, c.seq, kAckLimit);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, "rejected");
  EXPECT_NE(bad->reason.find("bad signature"), std::string::npos) << bad->reason;
  EXPECT_EQ(rig_.stop_lower(), 0);
}

TEST(LowerCommandLine, SignaturesRequiredWithoutATrustedKeyIsExitTwoWithOneLine) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("relay_e2e_lower_nokeys_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ChildProcess lower({RELAY_LOWER_BINARY, "--can", "slcan:/nonexistent", "--db",
                      "host=127.0.0.1 port=1 dbname=unused connect_timeout=1"},
                     dir / "relay-lower.log");
  const auto code = lower.wait(milliseconds(10000));
  std::string out = lower.output();
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(code) << "relay-lower kept running";
  EXPECT_EQ(*code, 2) << out;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_EQ(out.find('\n'), std::string::npos) << out;
  EXPECT_EQ(out.rfind("relay-lower: error: signing.trusted_keys is empty", 0), 0u) << out;
}

}  // namespace
}  // namespace relay::e2e

// relay-db command stop|fault-reset as an operator login: the seq the database hands out, the
// signature the robot will verify, the wait for the robot's ack and its exit code.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <thread>

#include "process.hpp"
#include "relay/db/command_sql.hpp"
#include "relay/signing/key_files.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

namespace fs = std::filesystem;

testing::ProcessResult relay_db(const std::string& args) {
  return testing::run_process(std::string(RELAY_DB_BINARY) + " " + args);
}

// The fetch's signature column: hex digits (encode(..., 'hex')).
std::vector<std::uint8_t> from_hex(std::string_view text) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < text.size(); i += 2) {
    out.push_back(
        static_cast<std::uint8_t>(std::stoi(std::string(text.substr(i, 2)), nullptr, 16)));
  }
  return out;
}

// The row as the robot reads it: relay-lower's own fetch query, converted the way it converts.
Command fetch_as_robot(db::Connection& conn, std::int32_t robot, std::int64_t seq) {
  db::Result r =
      conn.exec(db::kFetchCommandsSql,
                db::Params().add(robot).add(seq - 1).add(std::int64_t{1000}).add("{}").add("{}"));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < r.rows(); ++i) {
    if (r.int64(i, 0) != seq) continue;
    Command c;
    c.robot_id = robot;
    c.seq = seq;
    c.issued_at = TimePoint(std::chrono::microseconds(std::stoll(std::string(r.text(i, 1)))));
    c.expires_at = TimePoint(std::chrono::microseconds(std::stoll(std::string(r.text(i, 2)))));
    c.kind = r.text(i, 3);
    c.mode_text = r.text(i, 4);
    if (!r.is_null(i, 5)) c.speed_mps = r.float64(i, 5);
    c.twist = {r.is_null(i, 6) ? nan : r.float64(i, 6), r.is_null(i, 7) ? nan : r.float64(i, 7),
               r.is_null(i, 8) ? nan : r.float64(i, 8)};
    c.rule = r.text(i, 9);
    c.key_id = r.text(i, 10);
    if (!r.is_null(i, 11)) c.signature = from_hex(r.text(i, 11));
    return c;
  }
  throw std::runtime_error("seq " + std::to_string(seq) + " not fetched");
}

std::int64_t seq_in_output(const std::string& output) {
  const std::size_t at = output.find("seq ");
  if (at == std::string::npos) return -1;
  return std::stoll(output.substr(at + 4));
}

class RelayDbCommand : public ::testing::Test {
 protected:
  void SetUp() override { signing::write_key_pair(signing::generate_key_pair("ops-test"), keys_); }
  void TearDown() override { fs::remove_all(keys_); }

  std::string command(const std::string& verb, const std::string& extra = "") const {
    return "command " + verb + " --robot 7 --key '" + (keys_ / "ops-test.secret").string() +
           "' --db '" + operator_.dsn() + "' " + extra;
  }
  // Issues `count` commands as the host would (reserve, issue_command, commit); returns the last
  // seq.
  std::int64_t host_issues(int count) {
    db::Connection host = host_.connect();
    host.exec("BEGIN");
    const std::int64_t first =
        host.exec("SELECT reserve_command_seq(7, $1::integer)", db::Params().add(count))
            .int64(0, 0);
    for (int i = 0; i < count; ++i) {
      host.exec(
          "SELECT issue_command(7, $1, now(), now() + interval '1 s', 'mode', 'forward', 0.2, "
          "NULL, NULL, NULL, 'test', NULL, NULL)",
          db::Params().add(first + i));
    }
    host.exec("COMMIT");
    return first + count - 1;
  }
  // A robot that acks the next command of robot 7 with `status`.
  std::future<void> ack_next(const std::string& status, const std::string& reason) {
    return std::async(std::launch::async, [this, status, reason] {
      db::Connection owner = database_.connect();
      for (int i = 0; i < 500; ++i) {
        db::Result r = owner.exec(
            "SELECT max(seq) FROM commands c WHERE robot_id = 7 AND NOT EXISTS (SELECT 1 FROM "
            "command_acks a WHERE a.robot_id = 7 AND a.seq = c.seq)");
        if (!r.is_null(0, 0)) {
          owner.exec(
              "INSERT INTO command_acks VALUES (7, $1, $2, $3, now(), CASE WHEN $2 = 'executed' "
              "THEN now() END)",
              db::Params().add(r.int64(0, 0)).add(status).add(reason));
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    });
  }

  testing::TestDatabase database_;
  testing::TestLogin host_{database_, "host"};
  testing::TestLogin operator_{database_, "operator"};
  fs::path keys_ = fs::temp_directory_path() / ("relay_keys_" + testing::unique_suffix());
};

TEST_F(RelayDbCommand, StopTakesTheNextSeqAndTheHostGoesOnAfterIt) {
  EXPECT_EQ(host_issues(3), 3);
  const auto r = relay_db(command("stop", "--wait-ms 0"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(seq_in_output(r.output), 4) << r.output;
  EXPECT_NE(r.output.find("signed with key ops-test"), std::string::npos) << r.output;
  EXPECT_EQ(host_issues(2), 6);  // a host issuing after it still succeeds

  db::Connection owner = database_.connect();
  db::Result row = owner.exec(
      "SELECT kind, mode, speed_mps, issued_by, expires_at - issued_at FROM commands "
      "WHERE robot_id = 7 AND seq = 4");
  EXPECT_EQ(row.text(0, 0), "mode");
  EXPECT_EQ(row.text(0, 1), "stop");
  EXPECT_EQ(row.float64(0, 2), 0.0);
  EXPECT_EQ(row.text(0, 3), operator_.name());
  EXPECT_EQ(row.text(0, 4), "00:00:02");
}

TEST_F(RelayDbCommand, TheStoredRowCarriesASignatureTheRobotVerifies) {
  host_issues(1);
  for (const std::string verb : {"stop", "fault-reset"}) {
    const auto r = relay_db(command(verb, "--wait-ms 0 --lifetime-ms 1500"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    db::Connection owner = database_.connect();
    Command c = fetch_as_robot(owner, 7, seq_in_output(r.output));
    EXPECT_EQ(c.kind, verb == "stop" ? "mode" : "fault_reset");
    EXPECT_EQ(c.expires_at - c.issued_at, std::chrono::milliseconds(1500));
    signing::SignatureVerifier verifier;
    const auto [id, key] = signing::load_public_key(keys_ / "ops-test.pub");
    verifier.add_key(id, key);
    EXPECT_EQ(verifier.verify(c), signing::Verification::kValid) << verb;
    Command other_robot = c;
    other_robot.robot_id = 8;
    EXPECT_EQ(verifier.verify(other_robot), signing::Verification::kBadSignature);
    Command other_seq = c;
    ++other_seq.seq;
    EXPECT_EQ(verifier.verify(other_seq), signing::Verification::kBadSignature);
  }
}

TEST_F(RelayDbCommand, WaitsForTheAckAndExitsByItsStatus) {
  auto robot = ack_next("executed", "");
  auto r = relay_db(command("stop", "--wait-ms 5000"));
  robot.get();
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(" executed"), std::string::npos) << r.output;

  robot = ack_next("rejected", "bad signature");
  r = relay_db(command("fault-reset", "--wait-ms 5000"));
  robot.get();
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("rejected: bad signature"), std::string::npos) << r.output;

  r = relay_db(command("stop", "--wait-ms 200"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("not acked within 200 ms"), std::string::npos) << r.output;
}

TEST_F(RelayDbCommand, UnsignedWithoutAKey) {
  const auto r = relay_db("command stop --robot 7 --wait-ms 0 --db '" + operator_.dsn() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("unsigned"), std::string::npos) << r.output;
  EXPECT_EQ(database_.connect()
                .exec("SELECT count(*) FROM commands WHERE key_id IS NULL AND signature IS NULL")
                .int64(0, 0),
            1);
}

TEST_F(RelayDbCommand, BadInputExits2WithOneLine) {
  const fs::path garbage = keys_ / "garbage.secret";
  std::ofstream(garbage) << "not a key\n";
  fs::permissions(garbage, fs::perms::owner_read | fs::perms::owner_write);
  const std::string db = " --db '" + operator_.dsn() + "'";
  for (const std::string& args :
       {"command jump --robot 7" + db, "command stop" + db, "command --robot 7" + db,
        "command stop --robot 7 --key '" + garbage.string() + "'" + db,
        "command stop --robot 7 --key '" + (keys_ / "ops-test.pub").string() + "'" + db,
        "command stop --robot 7 --key '" + (keys_ / "missing.secret").string() + "'" + db,
        "command stop --robot 7 --lifetime-ms 0" + db, "command stop --robot 7 --wait-ms -1" + db,
        "command stop --robot seven" + db}) {
    const auto r = relay_db(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << args << ": " << r.output;
  }
  EXPECT_EQ(database_.connect().exec("SELECT count(*) FROM commands").int64(0, 0), 0);
}

}  // namespace
}  // namespace relay

// relay-host as a process, as a least-privileged writer login, against the simulated laser:
// runs killed and stopped, what they record, and what they sign.
#include <gtest/gtest.h>
#include <signal.h>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "relay/cli/child_process.hpp"
#include "relay/signing/key_files.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_world/world.hpp"
#include "run_until.hpp"
#include "stored_commands.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

constexpr std::int32_t kRobot = 4;

// The simulated UST-10LX on a thread of its own, in front of a wall.
class Laser {
 public:
  Laser()
      : world_(
            sim_world::World::load(std::string(RELAY_SIM_WORLD_SCENARIO_DIR) + "/wall_ahead.json")),
        sensor_(io_, world_, 0),
        thread_([this] { io_.run(); }) {}
  ~Laser() {
    io_.post([this] { sensor_.stop(); });
    work_.reset();
    io_.stop();
    thread_.join();
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(sensor_.port()); }

 private:
  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_{
      io_.get_executor()};
  sim_world::World world_;
  sim_laser::LaserSimulator sensor_;
  std::thread thread_;
};

class RelayHostRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("host_run_" + testing::unique_suffix());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> argv(const testing::TestLogin& login,
                                std::vector<std::string> extra) const {
    std::vector<std::string> a = {RELAY_HOST_BINARY, "run",           "--db",
                                  login.dsn(),       "--robot-id",    std::to_string(kRobot),
                                  "--laser",         laser_.address()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  std::int64_t stored_scans(db::Connection& conn) {
    return conn
        .exec("SELECT count(*) FROM laser_scans WHERE robot_id = $1", db::Params().add(kRobot))
        .int64(0, 0);
  }
  // relay-host runs in its own process: nothing runs on this io_context, so run_until only
  // polls (a millisecond apart) until the rows are there or the safety limit has passed.
  void wait_for_stored_scans(db::Connection& conn, std::int64_t count,
                             std::chrono::milliseconds limit) {
    boost::asio::io_context idle;
    relay::test::run_until(
        idle, [&] { return stored_scans(conn) >= count; }, limit);
  }

  std::filesystem::path dir_;
  Laser laser_;
};

struct RunRecord {
  bool clean = false;
  std::int64_t first = 0, assigned_upto = 0, written = 0, stored = 0, missing = -1, dropped = -1;
};

RunRecord run_record(db::Connection& conn, std::int64_t run_id) {
  db::Result r = conn.exec(
      "SELECT clean, first_scan_seq, scans_assigned_upto, scans_written, scans_stored, "
      "scans_missing, coalesce(scans_dropped, -1) FROM host_run_scans WHERE robot_id = $1 AND "
      "run_id = $2",
      db::Params().add(kRobot).add(run_id));
  EXPECT_EQ(r.rows(), 1) << "run " << run_id;
  if (r.rows() != 1) return {};
  return {r.text(0, 0) == "t", r.int64(0, 1), r.int64(0, 2), r.int64(0, 3),
          r.int64(0, 4),       r.int64(0, 5), r.int64(0, 6)};
}

TEST_F(RelayHostRun, AKilledRunShowsUncleanAndTheNextRunStartsAfterEverySeqItRecorded) {
  testing::TestDatabase database;
  testing::TestLogin writer(database, "host");
  db::Connection owner = database.connect();
  {
    cli::ChildProcess host(argv(writer, {}), dir_ / "killed.log");
    wait_for_stored_scans(owner, 20, std::chrono::seconds(30));
    ASSERT_GE(stored_scans(owner), 20) << host.output();
    ASSERT_EQ(::kill(host.pid(), SIGKILL), 0);
    EXPECT_EQ(host.wait(std::chrono::seconds(10)), 128 + SIGKILL);
    EXPECT_NE(host.output().find("commands are unsigned"), std::string::npos) << host.output();
  }
  const RunRecord killed = run_record(owner, 1);
  EXPECT_FALSE(killed.clean);
  EXPECT_EQ(killed.dropped, 0);  // as of its last progress: the database never went away
  // What it last recorded commits with the rows it counts, killed or not.
  EXPECT_EQ(killed.written, killed.stored);
  EXPECT_GE(killed.missing, 0);
  EXPECT_GE(killed.assigned_upto, killed.first + killed.stored - 1);

  const auto summary = dir_ / "summary.json";
  cli::ChildProcess again(argv(writer, {"--duration-s", "1.5", "--summary-json", summary.string()}),
                          dir_ / "again.log");
  ASSERT_EQ(again.wait(std::chrono::seconds(30)), 0) << again.output();
  const RunRecord next = run_record(owner, 2);
  const std::int64_t max_killed =
      owner
          .exec("SELECT max(scan_seq) FROM laser_scans WHERE robot_id = $1 AND scan_seq < $2",
                db::Params().add(kRobot).add(next.first))
          .int64(0, 0);
  EXPECT_GT(next.first, killed.assigned_upto);
  EXPECT_GT(next.first, max_killed);
  EXPECT_TRUE(next.clean);
  EXPECT_EQ(next.written, next.stored);
  EXPECT_EQ(next.missing, next.dropped);
  EXPECT_GT(next.stored, 0);
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(summary));
  EXPECT_EQ(s["host_run"], 2);
  EXPECT_EQ(s["outbox"]["scans_written"], next.written);
  EXPECT_EQ(s["outbox"]["run_stopped"], true);
}

TEST_F(RelayHostRun, ACleanSignedRunStoresWhatItCountsAndEveryCommandVerifies) {
  testing::TestDatabase database;
  testing::TestLogin writer(database, "host");
  db::Connection owner = database.connect();
  const signing::KeyPair pair = signing::generate_key_pair("host-run-test");
  signing::write_key_pair(pair, dir_ / "keys");
  std::ofstream(dir_ / "host.json") << R"({"signing": {"key_file": "keys/host-run-test.secret"}})";
  const auto summary = dir_ / "summary.json";
  cli::ChildProcess host(argv(writer, {"--config", (dir_ / "host.json").string(), "--duration-s",
                                       "2", "--summary-json", summary.string()}),
                         dir_ / "signed.log");
  ASSERT_EQ(host.wait(std::chrono::seconds(30)), 0) << host.output();
  EXPECT_EQ(host.output().find("unsigned"), std::string::npos) << host.output();

  const RunRecord run = run_record(owner, 1);
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(summary));
  EXPECT_TRUE(run.clean);
  EXPECT_GT(run.stored, 0);
  EXPECT_EQ(run.stored, stored_scans(owner));
  EXPECT_EQ(run.written, run.stored);
  EXPECT_EQ(s["outbox"]["scans_written"], run.stored);
  EXPECT_EQ(run.missing, 0);
  EXPECT_EQ(run.dropped, 0);
  EXPECT_EQ(s["signed"], true);

  const auto [key_id, public_key] = signing::load_public_key(dir_ / "keys" / "host-run-test.pub");
  signing::SignatureVerifier verifier;
  verifier.add_key(key_id, public_key);
  const std::vector<Command> commands = testing::read_commands(owner, kRobot);
  ASSERT_GE(commands.size(), 1u);
  EXPECT_EQ(static_cast<std::int64_t>(commands.size()), s["outbox"]["commands_written"]);
  for (const Command& c : commands) {
    EXPECT_EQ(verifier.verify(c), signing::Verification::kValid) << c.seq << " " << c.rule;
  }
}

// A bounded run that never reached its laser did nothing it was run for: exit 1 (README), after
// the summary of what it did (nothing), and what it recorded closes cleanly.
TEST_F(RelayHostRun, ABoundedRunThatNeverReachedTheLaserExits1) {
  testing::TestDatabase database;
  testing::TestLogin writer(database, "host");
  // Port 1 on the loopback: nothing listens there.
  cli::ChildProcess host({RELAY_HOST_BINARY, "run", "--db", writer.dsn(), "--robot-id",
                          std::to_string(kRobot), "--laser", "127.0.0.1:1", "--duration-s", "1.5"},
                         dir_ / "no_laser.log");
  ASSERT_EQ(host.wait(std::chrono::seconds(30)), 1) << host.output();
  EXPECT_NE(host.output().find("relay-host: error: laser 127.0.0.1:1 sent no scan during the run"),
            std::string::npos)
      << host.output();
  EXPECT_NE(host.output().find("\"scans\":0"), std::string::npos) << host.output();
  db::Connection owner = database.connect();
  EXPECT_TRUE(run_record(owner, 1).clean);
}

// One that had its laser and then lost it did its job until then: exit 0, the loss counted.
TEST_F(RelayHostRun, ABoundedRunThatLostTheLaserAfterReachingItExits0) {
  testing::TestDatabase database;
  testing::TestLogin writer(database, "host");
  db::Connection owner = database.connect();
  auto dropping = std::make_unique<Laser>();
  const auto summary = dir_ / "summary.json";
  cli::ChildProcess host(
      {RELAY_HOST_BINARY, "run", "--db", writer.dsn(), "--robot-id", std::to_string(kRobot),
       "--laser", dropping->address(), "--duration-s", "4", "--summary-json", summary.string()},
      dir_ / "dropped.log");
  wait_for_stored_scans(owner, 1, std::chrono::seconds(20));
  ASSERT_GT(stored_scans(owner), 0) << host.output();
  dropping.reset();  // the sensor goes away and its port with it
  ASSERT_EQ(host.wait(std::chrono::seconds(30)), 0) << host.output();
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(summary));
  EXPECT_GT(s["scans"].get<std::int64_t>(), 0);
  EXPECT_GT(s["laser_errors"].get<std::int64_t>(), 0) << host.output();
}

}  // namespace
}  // namespace relay

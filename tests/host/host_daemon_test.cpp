#include "relay/host/host_daemon.hpp"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <functional>

#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_world/world.hpp"
#include "run_until.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay::host {
namespace {

using relay::test::run_until;

TEST(HostDaemon, ScansAndDecisionsReachTheDatabaseAndARestartStartsARunAfterTheLast) {
  testing::TestDatabase database;
  testing::TestLogin writer(database, "host");
  db::Connection owner = database.connect();
  boost::asio::io_context io;
  sim_world::World world =
      sim_world::World::load(std::string(RELAY_SIM_WORLD_SCENARIO_DIR) + "/wall_ahead.json");
  sim_laser::LaserSimulator sensor(io, world, 0);
  // The simulator serves the world as it is; the world stands still in this test.

  outbox::OutboxOptions oo;
  oo.dsn = writer.dsn();
  oo.flush_period = std::chrono::milliseconds(20);
  HostDaemonOptions options;
  options.robot_id = 3;
  options.laser.address = "127.0.0.1";
  options.laser.port = sensor.port();
  options.commands.robot_id = 3;
  db::Connection conn(writer.dsn());
  std::vector<outbox::HostRun> runs;
  for (int run = 0; run < 2; ++run) {
    oo.run = outbox::start_host_run(conn, 3);
    runs.push_back(*oo.run);
    options.first_scan_seq = oo.run->first_scan_seq;
    outbox::Outbox outbox(oo);
    outbox.start();
    HostDaemon daemon(io, options, outbox);
    daemon.start();
    ASSERT_TRUE(run_until(io, [&] { return outbox.counters().scans_written >= 10; }));
    daemon.stop();
    io.run_for(std::chrono::milliseconds(50));
    outbox.stop();
    EXPECT_GE(daemon.commands().issued(), 1);
    EXPECT_TRUE(outbox.counters().run_stopped);
  }
  EXPECT_EQ(runs[1].run_id, runs[0].run_id + 1);
  // Two runs, one sequence: no scan or command seq was reused, and each run's counters are
  // what it stored.
  db::Result scans = owner.exec(
      "SELECT count(*), count(DISTINCT scan_seq), max(scan_seq), min(cardinality(ranges_mm)) "
      "FROM laser_scans WHERE robot_id = 3");
  EXPECT_EQ(scans.int64(0, 0), scans.int64(0, 1));
  EXPECT_EQ(scans.int64(0, 0), scans.int64(0, 2));
  EXPECT_EQ(scans.int64(0, 3), 1081);
  db::Result r = owner.exec(
      "SELECT run_id, clean, first_scan_seq, scans_assigned_upto, scans_written, scans_stored, "
      "scans_missing FROM host_run_scans WHERE robot_id = 3 ORDER BY run_id");
  ASSERT_EQ(r.rows(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(r.text(i, 1), "t");
    EXPECT_EQ(r.int64(i, 4), r.int64(i, 5));
    EXPECT_EQ(r.int64(i, 6), 0);
  }
  EXPECT_EQ(r.int64(1, 2), r.int64(0, 3) + 1);
  db::Result commands = owner.exec(
      "SELECT count(*), max(seq), min(rule), count(DISTINCT host_run) FROM commands "
      "WHERE robot_id = 3");
  EXPECT_EQ(commands.int64(0, 0), commands.int64(0, 1));
  EXPECT_EQ(commands.int64(0, 3), 2);
  // A wall 1 m ahead: the paper's rule turns (450 < d2 <= 1100 mm).
  EXPECT_NE(std::string(commands.text(0, 2)).find("paper."), std::string::npos);
  EXPECT_EQ(owner
                .exec("SELECT count(*) FROM commands WHERE robot_id = 3 AND mode NOT IN "
                      "('clockwise', 'anticlockwise')")
                .int64(0, 0),
            0);
}

}  // namespace
}  // namespace relay::host

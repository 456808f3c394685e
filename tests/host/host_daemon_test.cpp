#include "relay/host/host_daemon.hpp"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <functional>

#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_world/world.hpp"
#include "test_database.hpp"

namespace relay::host {
namespace {

bool run_until(boost::asio::io_context& io, const std::function<bool()>& done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    io.run_for(std::chrono::milliseconds(10));
  }
  return true;
}

TEST(HostDaemon, ScansAndDecisionsReachTheDatabaseAndSeqsContinueAfterARestart) {
  testing::TestDatabase database;
  boost::asio::io_context io;
  sim_world::World world =
      sim_world::World::load(std::string(RELAY_SIM_WORLD_SCENARIO_DIR) + "/wall_ahead.json");
  sim_laser::LaserSimulator sensor(io, world, 0);
  // The simulator serves the world as it is; the world stands still in this test.

  outbox::OutboxOptions oo;
  oo.dsn = database.dsn();
  oo.flush_period = std::chrono::milliseconds(20);
  HostDaemonOptions options;
  options.robot_id = 3;
  options.laser.address = "127.0.0.1";
  options.laser.port = sensor.port();
  options.commands.robot_id = 3;
  db::Connection conn = database.connect();
  for (int run = 0; run < 2; ++run) {
    options.last_command_seq =
        conn.exec("SELECT coalesce(max(seq), 0) FROM commands WHERE robot_id = 3").int64(0, 0);
    options.last_scan_seq =
        conn.exec("SELECT coalesce(max(scan_seq), 0) FROM laser_scans WHERE robot_id = 3")
            .int64(0, 0);
    outbox::Outbox outbox(oo);
    outbox.start();
    HostDaemon daemon(io, options, outbox);
    daemon.start();
    ASSERT_TRUE(run_until(io, [&] { return outbox.counters().scans_written >= 10 * (run + 1); }));
    daemon.stop();
    io.run_for(std::chrono::milliseconds(50));
    outbox.stop();
    EXPECT_GE(daemon.commands().issued(), 1);
  }
  // Two runs, one sequence: no scan or command seq was reused.
  db::Result scans = conn.exec(
      "SELECT count(*), count(DISTINCT scan_seq), max(scan_seq), min(cardinality(ranges_mm)) "
      "FROM laser_scans WHERE robot_id = 3");
  EXPECT_EQ(scans.int64(0, 0), scans.int64(0, 1));
  EXPECT_EQ(scans.int64(0, 0), scans.int64(0, 2));
  EXPECT_EQ(scans.int64(0, 3), 1081);
  db::Result commands =
      conn.exec("SELECT count(*), max(seq), min(rule) FROM commands WHERE robot_id = 3");
  EXPECT_EQ(commands.int64(0, 0), commands.int64(0, 1));
  // A wall 1 m ahead: the paper's rule turns (450 < d2 <= 1100 mm).
  EXPECT_NE(std::string(commands.text(0, 2)).find("paper."), std::string::npos);
  EXPECT_EQ(conn.exec("SELECT count(*) FROM commands WHERE robot_id = 3 AND mode NOT IN "
                      "('clockwise', 'anticlockwise')")
                .int64(0, 0),
            0);
}

}  // namespace
}  // namespace relay::host

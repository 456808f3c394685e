// Replay of recorded scans: the array text parser, the pacing, the database query against a real
// PostgreSQL, and the replayed scans arriving at a SCIP client over loopback TCP.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/db/params.hpp"
#include "relay/laser/scip_client.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_laser/scan_replay.hpp"
#include "relay/sim_world/world.hpp"
#include "test_database.hpp"

namespace relay::sim_laser {
namespace {

using namespace std::chrono_literals;
using relay::sim_world::LaserGeometry;

TEST(ParseIntArray, ReadsPostgresArrayText) {
  EXPECT_EQ(parse_int_array("{1,2,3}"), (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(parse_int_array("{}"), std::vector<std::uint32_t>{});
  EXPECT_EQ(parse_int_array("{4294967295}"), std::vector<std::uint32_t>{4294967295U});
  EXPECT_EQ(parse_int_array("{0,30000}"), (std::vector<std::uint32_t>{0, 30000}));
}

TEST(ParseIntArray, RefusesEverythingElse) {
  for (const char* text : {"", "1,2", "{1,2", "1,2}", "{1,,2}", "{,}", "{NULL}", "{1,NULL}", "{-1}",
                           "{1,a}", "{ 1}", "{1.5}", "{4294967296}", "{{1},{2}}"}) {
    EXPECT_THROW(parse_int_array(text), std::invalid_argument) << "'" << text << "'";
  }
}

RecordedScan recorded(std::int64_t seq, std::int64_t sensor_time_ms, std::uint32_t fill_mm,
                      int start = 0, int end = 1080) {
  RecordedScan scan;
  scan.scan_seq = seq;
  scan.sensor_time_ms = sensor_time_ms;
  scan.start_step = start;
  scan.end_step = end;
  scan.ranges_mm.assign(static_cast<std::size_t>(end - start + 1), fill_mm);
  return scan;
}

TEST(ScanReplay, FollowsTheRecordedPace) {
  ScanReplay replay({recorded(0, 1000, 500), recorded(1, 1025, 600), recorded(2, 1075, 700)});
  EXPECT_DOUBLE_EQ(replay.recorded_span_s(), 0.075);
  EXPECT_EQ(replay.at(0.0)[0], 500u);
  EXPECT_EQ(replay.at(0.024)[0], 500u);
  EXPECT_EQ(replay.at(0.030)[0], 600u);
  EXPECT_EQ(replay.at(0.080)[0], 700u);
  // Looping: the cycle is the span plus one scan period.
  EXPECT_EQ(replay.at(0.130)[0], 600u);
  EXPECT_EQ(replay.position(), 1u);
  EXPECT_EQ(replay.at(-1.0)[0], 500u);  // a clock that went backwards starts over
}

TEST(ScanReplay, StopsAtTheLastScanWhenNotLooping) {
  ScanReplay timed({recorded(0, 0, 500), recorded(1, 25, 600)}, false);
  EXPECT_EQ(timed.at(10.0)[0], 600u);
  ScanReplay stepped({recorded(0, 0, 500), recorded(1, 25, 600)}, false);
  EXPECT_EQ(stepped.next()[0], 500u);
  EXPECT_EQ(stepped.next()[0], 600u);
  EXPECT_EQ(stepped.next()[0], 600u);
}

TEST(ScanReplay, UnwrapsTheSensorClockAndBridgesGaps) {
  const std::int64_t wrap = 1 << 24;
  ScanReplay replay({recorded(0, wrap - 10, 500), recorded(1, 15, 600), recorded(2, 15, 700),
                     recorded(3, 600'000, 800)});
  // 25 ms across the wrap, a repeated timestamp and a ten-minute pause count as one period.
  EXPECT_NEAR(replay.recorded_span_s(), 0.075, 1e-12);
}

TEST(ScanReplay, NextCyclesInOrderAndPartialScansAreWidened) {
  ScanReplay replay({recorded(0, 0, 500, 100, 102), recorded(1, 25, 600)});
  const auto& first = replay.next();
  ASSERT_EQ(first.size(), LaserGeometry::kBeams);
  EXPECT_EQ(first[99], 1u);  // no-return code outside the recorded steps
  EXPECT_EQ(first[100], 500u);
  EXPECT_EQ(first[102], 500u);
  EXPECT_EQ(first[103], 1u);
  EXPECT_EQ(replay.next()[0], 600u);
  EXPECT_EQ(replay.next()[100], 500u);  // looped
  EXPECT_THROW(ScanReplay({}), std::invalid_argument);
}

class ReplayDatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override { spdlog::set_level(spdlog::level::warn); }

  static std::string array_text(const std::vector<std::uint32_t>& values) {
    std::string text = "{";
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (i) text += ",";
      text += std::to_string(values[i]);
    }
    return text + "}";
  }
  void insert(db::Connection& conn, std::int64_t robot, std::int64_t seq, std::int64_t sensor_ms,
              const std::string& host_time, std::uint32_t fill_mm, int start = 0, int end = 1080) {
    const std::vector<std::uint32_t> ranges(static_cast<std::size_t>(end - start + 1),
                                            fill_mm + static_cast<std::uint32_t>(seq));
    conn.exec(
        "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
        "end_step, ranges_mm) VALUES ($1, $2, $3, $4::timestamptz, $5, $6, $7::integer[])",
        db::Params()
            .add(robot)
            .add(seq)
            .add(sensor_ms)
            .add(host_time)
            .add(static_cast<std::int64_t>(start))
            .add(static_cast<std::int64_t>(end))
            .add(array_text(ranges)));
  }

  relay::testing::TestDatabase database_;
};

TEST_F(ReplayDatabaseTest, LoadsOneRobotsScansInTimeOrderWithinTheRange) {
  db::Connection conn = database_.connect();
  // Inserted out of order; robot 2's scan must not appear.
  insert(conn, 1, 2, 1050, "2026-12-14 06:00:00.050+00", 1000);
  insert(conn, 1, 0, 1000, "2026-12-14 06:00:00.000+00", 1000);
  insert(conn, 1, 1, 1025, "2026-12-14 06:00:00.025+00", 1000);
  insert(conn, 2, 0, 1000, "2026-12-14 06:00:00.010+00", 5000);

  ReplaySelection all;
  all.robot_id = 1;
  const auto scans = load_recorded_scans(conn, all);
  ASSERT_EQ(scans.size(), 3u);
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].scan_seq, static_cast<std::int64_t>(i));
    ASSERT_EQ(scans[i].ranges_mm.size(), LaserGeometry::kBeams);
    EXPECT_EQ(scans[i].ranges_mm[540], 1000u + i);
    EXPECT_TRUE(scans[i].intensities.empty());
  }
  EXPECT_EQ(scans[1].sensor_time_ms, 1025);

  ReplaySelection window = all;
  window.from = "2026-12-14 06:00:00.020+00";
  window.to = "2026-12-14 06:00:00.030+00";
  const auto middle = load_recorded_scans(conn, window);
  ASSERT_EQ(middle.size(), 1u);
  EXPECT_EQ(middle[0].scan_seq, 1);

  ReplaySelection nobody;
  nobody.robot_id = 99;
  EXPECT_TRUE(load_recorded_scans(conn, nobody).empty());
}

TEST_F(ReplayDatabaseTest, RefusesRowsOutsideTheSensorsSteps) {
  db::Connection conn = database_.connect();
  insert(conn, 3, 0, 0, "2026-12-14 06:00:00+00", 1000, 1000, 1100);
  ReplaySelection selection;
  selection.robot_id = 3;
  EXPECT_THROW(load_recorded_scans(conn, selection), std::runtime_error);
}

TEST_F(ReplayDatabaseTest, ABadTimeBoundIsADatabaseError) {
  db::Connection conn = database_.connect();
  ReplaySelection selection;
  selection.robot_id = 1;
  selection.from = "not a time";
  EXPECT_THROW(load_recorded_scans(conn, selection), std::exception);
}

TEST_F(ReplayDatabaseTest, TheRecordedScansReachAScipClient) {
  db::Connection conn = database_.connect();
  for (int seq = 0; seq < 5; ++seq) {
    insert(conn, 7, seq, 1000 + 25 * seq,
           "2026-12-14 06:00:00." + std::to_string(100 + 25 * seq) + "+00", 2000);
  }
  ReplaySelection selection;
  selection.robot_id = 7;
  ScanReplay replay(load_recorded_scans(conn, selection));

  boost::asio::io_context io;
  LaserSimulatorOptions options;
  options.scan_period = 5ms;
  LaserSimulator laser(io, ScanSource([&replay] { return replay.next(); }), 0, options);
  relay::laser::ScipClientConfig config;
  config.address = "127.0.0.1";
  config.port = laser.port();
  relay::laser::ScipClient client(io, config);
  std::vector<std::uint32_t> front_ranges;
  boost::asio::steady_timer guard(io);
  client.start_streaming(
      [&](const relay::laser::LaserScan& scan) {
        front_ranges.push_back(scan.ranges_mm.at(540));
        if (front_ranges.size() == 7) {
          client.stop();
          laser.stop();
          guard.cancel();
        }
      },
      [](const relay::laser::LaserError&) {});
  guard.expires_after(10s);
  guard.async_wait([&](const boost::system::error_code& ec) {
    if (!ec) {
      client.stop();
      laser.stop();
    }
  });
  io.run();
  ASSERT_EQ(front_ranges.size(), 7u);
  // Consecutive recorded scans in order, wrapping after the fifth (each scan carries 2000 +
  // its scan_seq).
  for (std::size_t i = 1; i < front_ranges.size(); ++i) {
    const std::uint32_t expected = front_ranges[i - 1] == 2004 ? 2000 : front_ranges[i - 1] + 1;
    EXPECT_EQ(front_ranges[i], expected) << "scan " << i;
  }
}

TEST(RelaySimLaserReplayCli, InconsistentReplayFlagsExitTwo) {
  const std::string exe = RELAY_SIM_LASER_EXE;
  for (const std::string& args :
       {std::string("--replay-db dbname=x"), std::string("--replay-robot 1"),
        std::string("--replay-from 2026-01-01"),
        std::string("--replay-db dbname=x --replay-robot 1 --replay-pace warp"),
        std::string("--replay-db dbname=x --replay-robot 1 --scenario /nonexistent.json"),
        std::string("--replay-robot abc --replay-db dbname=x")}) {
    const int status = std::system((exe + " --port 0 " + args + " >/dev/null 2>&1").c_str());
    ASSERT_TRUE(WIFEXITED(status)) << args;
    EXPECT_EQ(WEXITSTATUS(status), 2) << args;
  }
}

}  // namespace
}  // namespace relay::sim_laser

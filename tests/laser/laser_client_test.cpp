// The client against the simulator over TCP on 127.0.0.1, both on one io_context.
#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <optional>
#include <vector>

#include "relay/laser/scip_client.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/sim_laser/laser_simulator.hpp"
#include "relay/sim_world/world.hpp"
#include "run_until.hpp"

namespace relay::laser {
namespace {

using relay::sim_laser::LaserSimulator;
using relay::sim_laser::LaserSimulatorOptions;
using relay::sim_world::Scenario;
using relay::sim_world::Wall;
using relay::sim_world::World;

// A wall 1 m in front of the laser (laser at x = 0.3 m on the robot at the origin).
Scenario wall_one_metre_ahead() {
  Scenario scenario;
  scenario.walls.push_back(Wall{{1.3, -5.0}, {1.3, 5.0}});
  return scenario;
}

// Runs the io_context until `done` holds or a generous safety limit passes; the limit only keeps
// a broken build from hanging, it is not what the tests measure.
using relay::test::run_until;

void drain(boost::asio::io_context& io) {
  for (int i = 0; i < 20; ++i) {
    if (io.stopped()) io.restart();
    io.run_for(std::chrono::milliseconds(5));
  }
}

class ScipClientTest : public ::testing::Test {
 protected:
  ScipClientConfig config_for(const LaserSimulator& sim) const {
    ScipClientConfig config;
    config.address = "127.0.0.1";
    config.port = sim.port();
    config.connect_timeout = std::chrono::milliseconds(500);
    // Generous: the tests share two cores with builds; the mute test shortens it explicitly.
    config.reply_timeout = std::chrono::milliseconds(1500);
    config.reconnect_initial_backoff = std::chrono::milliseconds(10);
    config.reconnect_max_backoff = std::chrono::milliseconds(40);
    return config;
  }

  boost::asio::io_context io_;
  World world_{wall_one_metre_ahead()};
};

TEST_F(ScipClientTest, HandshakeReadsTheUst10lxParameters) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); }, [](const LaserError&) {});
  ASSERT_TRUE(run_until(io_, [&] { return !scans.empty(); }));
  const auto& info = client.sensor_info();
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->vendor, "Hokuyo Automatic Co., Ltd.");
  EXPECT_EQ(info->protocol, "SCIP 2.2");
  EXPECT_EQ(info->parameters.model, "UST-10LX");
  EXPECT_EQ(info->parameters.min_range_mm, 20U);
  EXPECT_EQ(info->parameters.max_range_mm, 30000U);
  EXPECT_EQ(info->parameters.angular_resolution, 1440);
  EXPECT_EQ(info->parameters.min_step, 0);
  EXPECT_EQ(info->parameters.max_step, 1080);
  EXPECT_EQ(info->parameters.front_step, 540);
  EXPECT_EQ(info->parameters.scan_rpm, 2400);
  EXPECT_FALSE(info->status_text.empty());
  EXPECT_EQ(sim.commands_received("SC"), 1U);
  EXPECT_EQ(sim.commands_received("BM"), 1U);
  EXPECT_EQ(sim.commands_received("TM"), 12U);  // TM0, 10 x TM1, TM2
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, StreamsMdScansOfTheWholeField) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  std::vector<LaserError> errors;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); },
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return scans.size() >= 5; }));
  EXPECT_TRUE(errors.empty());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const LaserScan& scan = scans[i];
    EXPECT_EQ(scan.scan_seq, i);
    ASSERT_EQ(scan.size(), 1081U);
    EXPECT_EQ(scan.start_step, 0);
    EXPECT_EQ(scan.end_step, 1080);
    EXPECT_NEAR(scan.angle_rad(0), -135.0 * std::numbers::pi / 180.0, 1e-9);
    EXPECT_NEAR(scan.angle_rad(540), 0.0, 1e-9);
    EXPECT_NEAR(scan.angle_rad(1080), 135.0 * std::numbers::pi / 180.0, 1e-9);
    EXPECT_TRUE(scan.is_valid(540));
    EXPECT_NEAR(static_cast<double>(scan.ranges_mm[540]), 1000.0, 1.0);
    // Straight right the wall is parallel and 5 m long: nothing returns, an error code is kept.
    EXPECT_FALSE(scan.is_valid(180));
    EXPECT_LT(scan.ranges_mm[180], kMinRangeValueMm);
    EXPECT_TRUE(scan.intensities.empty());
  }
  // The sensor clock moves forward between scans (no wrap within a test).
  EXPECT_GT(scans.back().sensor_timestamp_ms, scans.front().sensor_timestamp_ms);
  EXPECT_GE(scans.back().host_time, scans.front().host_time);
  client.stop();
  drain(io_);
  EXPECT_EQ(sim.commands_received("QT"), 1U);
  EXPECT_EQ(sim.commands_received("MD"), 1U);
}

TEST_F(ScipClientTest, StreamsIntensitiesWithMe) {
  LaserSimulator sim(io_, world_, 0);
  ScipClientConfig config = config_for(sim);
  config.intensities = true;
  config.start_step = 500;
  config.end_step = 580;
  config.cluster = 3;
  ScipClient client(io_, config);
  std::vector<LaserScan> scans;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); }, [](const LaserError&) {});
  ASSERT_TRUE(run_until(io_, [&] { return scans.size() >= 2; }));
  ASSERT_EQ(scans[0].size(), 27U);  // 81 steps in clusters of 3
  EXPECT_EQ(scans[0].intensities.size(), 27U);
  // Cluster 13 covers steps 539..541; its angle is the middle step, straight ahead.
  EXPECT_NEAR(scans[0].angle_rad(13), 0.0, 1e-9);
  EXPECT_GT(scans[0].intensities[13], 0U);
  EXPECT_EQ(sim.commands_received("ME"), 1U);
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, ReadsASingleScanWithGd) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  std::optional<LaserScan> scan;
  std::optional<LaserError> error;
  bool done = false;
  client.read_single_scan(
      [&](const std::optional<LaserScan>& s, const std::optional<LaserError>& e) {
        scan = s;
        error = e;
        done = true;
      });
  ASSERT_TRUE(run_until(io_, [&] { return done; }));
  ASSERT_FALSE(error.has_value()) << error->message;
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->size(), 1081U);
  EXPECT_NEAR(static_cast<double>(scan->ranges_mm[540]), 1000.0, 1.0);
  EXPECT_EQ(sim.commands_received("GD"), 1U);

  // A second single scan reuses the connection.
  done = false;
  client.read_single_scan([&](const std::optional<LaserScan>& s, const std::optional<LaserError>&) {
    scan = s;
    done = true;
  });
  ASSERT_TRUE(run_until(io_, [&] { return done; }));
  EXPECT_TRUE(scan.has_value());
  EXPECT_EQ(client.connections_established(), 1U);
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, ReconnectsAfterADroppedConnectionAndResumesStreaming) {
  LaserSimulatorOptions options;
  options.drop_after_scans = 3;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  std::vector<LaserError> errors;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); },
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return scans.size() >= 8; }));
  EXPECT_GE(client.connections_established(), 3U);
  EXPECT_GE(sim.connections_accepted(), 3U);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.front().kind, LaserErrorKind::kConnectionLost);
  // Sequence numbers continue across connections: consumers see one stream.
  for (std::size_t i = 0; i < scans.size(); ++i) EXPECT_EQ(scans[i].scan_seq, i);
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, AScanWithABadChecksumIsReportedAndSkipped) {
  LaserSimulatorOptions options;
  options.corrupt_every_scans = 3;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  std::vector<LaserError> errors;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); },
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return scans.size() >= 6; }));
  ASSERT_GE(errors.size(), 2U);
  for (const auto& e : errors) {
    EXPECT_EQ(e.kind, LaserErrorKind::kProtocol);
    EXPECT_NE(e.message.find("checksum_mismatch"), std::string::npos) << e.message;
  }
  // The stream went on over the same connection; every delivered scan is intact.
  EXPECT_EQ(client.connections_established(), 1U);
  for (const auto& scan : scans) EXPECT_NEAR(static_cast<double>(scan.ranges_mm[540]), 1000.0, 1.0);
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, ASensorThatNeverAnswersTimesOut) {
  LaserSimulatorOptions options;
  options.mute = true;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClientConfig config = config_for(sim);
  config.reconnect = false;
  config.reply_timeout = std::chrono::milliseconds(200);
  ScipClient client(io_, config);
  std::vector<LaserError> errors;
  client.start_streaming([](const LaserScan&) { FAIL() << "a mute sensor produced a scan"; },
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return !errors.empty() && !client.running(); }));
  ASSERT_EQ(errors.size(), 1U);
  EXPECT_EQ(errors[0].kind, LaserErrorKind::kTimeout);
  EXPECT_EQ(errors[0].command, "SCIP2.0");
  EXPECT_EQ(sim.connections_accepted(), 1U);
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, ARefusedConnectionIsReportedAndRetried) {
  std::uint16_t closed_port = 0;
  {
    boost::asio::ip::tcp::acceptor probe(
        io_, boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
    closed_port = probe.local_endpoint().port();
  }
  ScipClientConfig config;
  config.address = "127.0.0.1";
  config.port = closed_port;
  config.reconnect_initial_backoff = std::chrono::milliseconds(5);
  config.reconnect_max_backoff = std::chrono::milliseconds(10);
  config.max_reconnect_attempts = 2;
  ScipClient client(io_, config);
  std::vector<LaserError> errors;
  client.start_streaming([](const LaserScan&) {},
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return !client.running(); }));
  ASSERT_EQ(errors.size(), 3U);  // the first attempt and two retries
  for (const auto& e : errors) EXPECT_EQ(e.kind, LaserErrorKind::kConnectFailed);
}

TEST_F(ScipClientTest, AnErrorStatusIsSurfacedWithItsMeaning) {
  LaserSimulator sim(io_, world_, 0);
  ScipClientConfig config = config_for(sim);
  config.end_step = 1200;  // beyond AMAX
  config.reconnect = false;
  ScipClient client(io_, config);
  std::vector<LaserError> errors;
  client.start_streaming([](const LaserScan&) {},
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return !client.running(); }));
  ASSERT_EQ(errors.size(), 1U);
  EXPECT_EQ(errors[0].kind, LaserErrorKind::kSensorStatus);
  EXPECT_EQ(errors[0].status, "04");
  EXPECT_NE(errors[0].message.find("end step is out of range"), std::string::npos);
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, ASingleScanWhileStreamingIsRefused) {
  LaserSimulator sim(io_, world_, 0);
  ScipClient client(io_, config_for(sim));
  std::size_t scans = 0;
  client.start_streaming([&](const LaserScan&) { ++scans; }, [](const LaserError&) {});
  ASSERT_TRUE(run_until(io_, [&] { return scans >= 1; }));
  std::optional<LaserError> error;
  client.read_single_scan(
      [&](const std::optional<LaserScan>&, const std::optional<LaserError>& e) { error = e; });
  ASSERT_TRUE(run_until(io_, [&] { return error.has_value(); }));
  EXPECT_EQ(error->kind, LaserErrorKind::kBusy);
  client.stop();
  drain(io_);
}

double ms_between(std::chrono::system_clock::time_point a,
                  std::chrono::system_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(a - b).count();
}

// The TM exchange at connect maps the sensor's clock (here 12345678 ms at power-on, 50 ppm fast)
// onto the host's; every scan's step-0 time lands on the simulator's truth.
TEST_F(ScipClientTest, MapsTheSensorClockOntoTheHostClock) {
  LaserSimulatorOptions options;
  options.clock_start_ms = 12345678.0;
  options.clock_drift_ppm = 50.0;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); }, [](const LaserError&) {});
  ASSERT_TRUE(run_until(io_, [&] { return scans.size() >= 40; }));
  client.stop();
  drain(io_);
  double worst_ms = 0.0;
  double worst_offset_ms = 0.0;
  for (const auto& scan : scans) {
    ASSERT_TRUE(scan.sensor_time.has_value());
    ASSERT_TRUE(scan.clock_offset_ms.has_value());
    ASSERT_TRUE(scan.clock_drift_ppm.has_value());
    const auto s = static_cast<double>(scan.sensor_timestamp_ms);  // no wrap below 2^24
    const auto truth = sim.sensor_clock().host_time_of(s);
    worst_ms = std::max(worst_ms, std::abs(ms_between(*scan.sensor_time, truth)));
    // The published line evaluated at this scan, against the true host time of s.
    const double mapped = *scan.clock_offset_ms + s * (1.0 + *scan.clock_drift_ppm / 1e6);
    const double true_ms =
        std::chrono::duration<double, std::milli>(truth.time_since_epoch()).count();
    worst_offset_ms = std::max(worst_offset_ms, std::abs(mapped - true_ms));
    // The mapped step-0 time precedes the arrival: the scan is sent once complete.
    EXPECT_LT(*scan.sensor_time, scan.host_time);
  }
  std::printf(
      "clock mapping over %zu scans: worst |sensor_time - truth| %.3f ms, "
      "worst |offset line - truth| %.3f ms, drift estimate %.1f ppm\n",
      scans.size(), worst_ms, worst_offset_ms, *scans.back().clock_drift_ppm);
  EXPECT_LT(worst_ms, 5.0);
  EXPECT_LT(worst_offset_ms, 5.0);
}

TEST_F(ScipClientTest, UnwrapsTheSensorClockPastTwentyFourBits) {
  LaserSimulatorOptions options;
  options.clock_start_ms = kScipTimestampModulus - 300.0;  // wraps 0.3 s after power-on
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); }, [](const LaserError&) {});
  ASSERT_TRUE(run_until(io_, [&] {
    return !scans.empty() && scans.back().sensor_timestamp_ms < 1000U && scans.size() > 5;
  }));
  client.stop();
  drain(io_);
  const LaserScan& last = scans.back();
  ASSERT_TRUE(last.sensor_time.has_value());
  const auto truth = sim.sensor_clock().host_time_of(kScipTimestampModulus +
                                                     static_cast<double>(last.sensor_timestamp_ms));
  EXPECT_LT(std::abs(ms_between(*last.sensor_time, truth)), 5.0);
}

TEST_F(ScipClientTest, ASensorThatRefusesTimeAdjustStillStreams) {
  LaserSimulatorOptions options;
  options.identity.supports_time_adjust = false;
  LaserSimulator sim(io_, world_, 0, options);
  ScipClient client(io_, config_for(sim));
  std::vector<LaserScan> scans;
  std::vector<LaserError> errors;
  client.start_streaming([&](const LaserScan& s) { scans.push_back(s); },
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return scans.size() >= 3; }));
  EXPECT_TRUE(errors.empty());
  for (const auto& scan : scans) {
    EXPECT_FALSE(scan.sensor_time.has_value());
    EXPECT_FALSE(scan.clock_offset_ms.has_value());
    EXPECT_FALSE(scan.clock_drift_ppm.has_value());
  }
  EXPECT_EQ(sim.commands_received("TM"), 1U);  // refused at TM0, not asked again
  client.stop();
  drain(io_);
}

TEST_F(ScipClientTest, APeerThatNeverEndsAReplyIsAProtocolError) {
  // A fake "sensor" that answers with endless bytes and no blank line.
  boost::asio::ip::tcp::acceptor acceptor(
      io_, boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
  boost::asio::ip::tcp::socket peer(io_);
  const std::string junk(8192, 'x');
  bool writing = true;
  std::function<void()> pump = [&] {
    boost::asio::async_write(peer, boost::asio::buffer(junk),
                             [&](const boost::system::error_code& ec, std::size_t) {
                               if (!ec && writing) pump();
                             });
  };
  acceptor.async_accept(peer, [&](const boost::system::error_code& ec) {
    if (!ec) pump();
  });
  ScipClientConfig config;
  config.address = "127.0.0.1";
  config.port = acceptor.local_endpoint().port();
  config.reconnect = false;
  ScipClient client(io_, config);
  std::vector<LaserError> errors;
  client.start_streaming([](const LaserScan&) {},
                         [&](const LaserError& e) { errors.push_back(e); });
  ASSERT_TRUE(run_until(io_, [&] { return !client.running(); }));
  writing = false;
  ASSERT_EQ(errors.size(), 1U);
  EXPECT_EQ(errors[0].kind, LaserErrorKind::kProtocol);
  EXPECT_NE(errors[0].message.find("blank line"), std::string::npos) << errors[0].message;
  boost::system::error_code ignored;
  peer.close(ignored);
  drain(io_);
}

}  // namespace
}  // namespace relay::laser
